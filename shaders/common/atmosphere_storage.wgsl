// The atmosphere as a read-only storage buffer, composed in place of
// common/atmosphere_uniform.wgsl for the frame passes (`gpu::shader::AtmosphereBinding`). Their
// loops and branches read it (the aerial perspective's march sums the constituents over their
// layers): lavapipe compiles a pass anew, and keeps the code, each time a uniform that a loop or
// a branch reads is written, which a re-bake does; a storage buffer it does not inline
// (docs/reliability.md, "What the soak found").
// #import common/atmosphere.wgsl

@group(0) @binding(0) var<storage, read> atmosphere: AtmosphereParams;
