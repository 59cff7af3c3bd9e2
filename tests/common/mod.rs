//! Helpers shared by the integration tests.

use skylut::gpu::GpuContext;

/// The GPU context, or None (with a message) where no adapter exists; under CI=true a missing
/// adapter fails the test instead, so a missing driver is never mistaken for a pass.
pub fn gpu_context() -> Option<GpuContext> {
    match GpuContext::new() {
        Ok(context) => Some(context),
        Err(error) if std::env::var("CI").as_deref() != Ok("true") => {
            eprintln!("skipping GPU test: {error}");
            None
        }
        Err(error) => panic!("CI=true and no GPU adapter: {error}"),
    }
}
