// The atmosphere as a uniform (common/atmosphere_bindings.wgsl): the bake's passes and hosts.
// #import common/atmosphere.wgsl

@group(0) @binding(0) var<uniform> atmosphere: AtmosphereParams;
