//! Timing of GPU passes: timestamp queries where the adapter has them, CPU wall-clock time of a
//! whole submission (submit to idle) where it has not. Every report says which it is.

use super::{GpuContext, GpuError};
use web_time::Instant;

/// Where a time came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimingSource {
    /// GPU timestamp queries around each pass.
    GpuTimestamps,
    /// CPU wall-clock time from submission until the GPU is idle, for a whole submission.
    CpuWallClock,
    /// The same, on a software adapter that has timestamps: they are CPU clock readings taken
    /// as the commands are processed, and lavapipe's miss the work of some passes (measured:
    /// a scattering-density pass of 14 s stamped 0.02 ms, a 1920 × 1080 frame's passes under
    /// 1 ms together), so each pass is submitted on its own and timed from submission to idle
    /// instead ([`Profiler::end_pass`]).
    SoftwareWallClock,
}

impl TimingSource {
    /// How the time was taken, in words (reports, manifests).
    pub fn label(&self) -> &'static str {
        match self {
            TimingSource::GpuTimestamps => "GPU timestamps",
            TimingSource::CpuWallClock => "CPU wall clock (adapter has no timestamp queries)",
            TimingSource::SoftwareWallClock => "CPU wall clock (software adapter)",
        }
    }
}

/// One timed pass (or, on the CPU fallback, one submission named by its passes).
#[derive(Clone, Debug)]
pub struct PassTiming {
    /// The pass's label.
    pub label: String,
    /// Its time, milliseconds.
    pub milliseconds: f64,
    /// How the time was taken.
    pub source: TimingSource,
}

/// Records passes into one command encoder and times them.
pub struct Profiler {
    /// Time each pass by wall clock though timestamps exist (a software adapter).
    software_wall_clock: bool,
    query_set: Option<wgpu::QuerySet>,
    resolve_buffer: Option<wgpu::Buffer>,
    capacity: u32,
    labels: Vec<String>,
    /// Passes already submitted and timed on their own ([`Profiler::end_pass`]).
    finished: Vec<PassTiming>,
}

impl Profiler {
    /// A profiler for up to `max_passes` passes per submission: GPU timestamps where the
    /// adapter has them and is a GPU, else wall-clock time ([`TimingSource`]).
    pub fn new(context: &GpuContext, max_passes: u32) -> Profiler {
        let software = context.adapter.is_software();
        // In a browser a readback cannot be waited for: its passes are timed by the clock
        // around their submission only ([`TimingSource::CpuWallClock`]).
        let timestamps = context.capabilities.timestamp_queries && !cfg!(target_arch = "wasm32");
        let (query_set, resolve_buffer) = if timestamps && !software {
            let query_set = context.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: max_passes * 2,
            });
            let resolve_buffer = context.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                size: max_passes as u64 * 2 * 8,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            (Some(query_set), Some(resolve_buffer))
        } else {
            (None, None)
        };
        Profiler {
            software_wall_clock: software && timestamps,
            query_set,
            resolve_buffer,
            capacity: max_passes,
            labels: Vec::new(),
            finished: Vec::new(),
        }
    }

    /// Ends the pass recorded last. Where passes are timed by wall clock, submits what
    /// `encoder` holds (that pass and the commands before it) on its own, waits for the
    /// adapter and keeps the time under the pass's label, so that a submission of several
    /// passes still reports each; `encoder` is then a new, empty encoder. With timestamps it
    /// does nothing.
    pub fn end_pass(
        &mut self,
        context: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<(), GpuError> {
        if self.query_set.is_some() || self.labels.is_empty() {
            return Ok(());
        }
        let recorded = std::mem::replace(
            encoder,
            context
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("after a timed pass"),
                }),
        );
        let start = Instant::now();
        context.queue.submit([recorded.finish()]);
        context.wait_idle()?;
        self.finished.push(PassTiming {
            label: std::mem::take(&mut self.labels).join(" + "),
            milliseconds: start.elapsed().as_secs_f64() * 1e3,
            source: self.source(),
        });
        Ok(())
    }

    /// How this profiler times passes on its device.
    pub fn source(&self) -> TimingSource {
        match (self.query_set.is_some(), self.software_wall_clock) {
            (true, _) => TimingSource::GpuTimestamps,
            (false, true) => TimingSource::SoftwareWallClock,
            (false, false) => TimingSource::CpuWallClock,
        }
    }

    /// Begins a compute pass named `label`, with timestamps around it where available.
    pub fn compute_pass<'encoder>(
        &mut self,
        encoder: &'encoder mut wgpu::CommandEncoder,
        label: &str,
    ) -> wgpu::ComputePass<'encoder> {
        let timestamp_writes = self.next_writes(label).map(|(query_set, begin, end)| {
            wgpu::ComputePassTimestampWrites {
                query_set,
                beginning_of_pass_write_index: Some(begin),
                end_of_pass_write_index: Some(end),
            }
        });
        encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(label),
            timestamp_writes,
        })
    }

    /// The timestamp writes for a render pass named `label`, to put in its descriptor.
    pub fn render_pass_writes(
        &mut self,
        label: &str,
    ) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        self.next_writes(label)
            .map(|(query_set, begin, end)| wgpu::RenderPassTimestampWrites {
                query_set,
                beginning_of_pass_write_index: Some(begin),
                end_of_pass_write_index: Some(end),
            })
    }

    fn next_writes(&mut self, label: &str) -> Option<(&wgpu::QuerySet, u32, u32)> {
        let index = self.labels.len() as u32;
        self.labels.push(label.to_owned());
        match &self.query_set {
            Some(query_set) if index < self.capacity => Some((query_set, index * 2, index * 2 + 1)),
            _ => None,
        }
    }

    /// Submits `encoder`, waits for the GPU and returns the time of each pass recorded since
    /// the last call: each ended pass's own, and one wall-clock entry for the passes since the
    /// last [`Profiler::end_pass`] (all of them where none was ended).
    pub fn submit_and_time(
        &mut self,
        context: &GpuContext,
        mut encoder: wgpu::CommandEncoder,
    ) -> Result<Vec<PassTiming>, GpuError> {
        let labels = std::mem::take(&mut self.labels);
        let timed = (labels.len() as u32).min(self.capacity);
        if let (Some(query_set), Some(resolve_buffer)) = (&self.query_set, &self.resolve_buffer) {
            if timed > 0 {
                encoder.resolve_query_set(query_set, 0..timed * 2, resolve_buffer, 0);
            }
            context.queue.submit([encoder.finish()]);
            let ticks: Vec<u64> = super::readback::read_buffer(context, resolve_buffer)?;
            let period_ns = context.queue.get_timestamp_period() as f64;
            Ok(labels
                .into_iter()
                .take(timed as usize)
                .enumerate()
                .map(|(index, label)| PassTiming {
                    label,
                    milliseconds: ticks[index * 2 + 1].saturating_sub(ticks[index * 2]) as f64
                        * period_ns
                        * 1e-6,
                    source: TimingSource::GpuTimestamps,
                })
                .collect())
        } else {
            let start = Instant::now();
            context.queue.submit([encoder.finish()]);
            context.wait_idle()?;
            let mut timings = std::mem::take(&mut self.finished);
            if !labels.is_empty() {
                timings.push(PassTiming {
                    label: labels.join(" + "),
                    milliseconds: start.elapsed().as_secs_f64() * 1e3,
                    source: self.source(),
                });
            }
            Ok(timings)
        }
    }
}
