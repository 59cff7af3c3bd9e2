# Sourced by the tools: the environment every GPU run of skylut wants. wgpu's Vulkan backend
# (its GL backend on llvmpipe mishandles 3D storage textures), and an XDG_RUNTIME_DIR, without
# which the window-system layer complains (a private temporary folder will do).
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}"
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "${XDG_RUNTIME_DIR}" ]; then
    XDG_RUNTIME_DIR="$(mktemp -d)"
    export XDG_RUNTIME_DIR
fi
