//! GPU timestamps turned into milliseconds with the device's timestampPeriod.

use super::{vk_check, Context, GpuError};
use ash::vk;
use std::sync::Arc;

pub struct TimestampQueries {
    raw: vk::QueryPool,
    capacity: u32,
    period_ns: f64,
    valid_bits: u32,
    ctx: Arc<Context>,
}

impl TimestampQueries {
    pub fn new(ctx: &Arc<Context>, capacity: u32) -> Result<Self, GpuError> {
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(capacity);
        // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
        let raw = vk_check("vkCreateQueryPool", unsafe {
            ctx.device.create_query_pool(&info, None)
        })?;
        // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
        let families = unsafe {
            ctx.instance()
                .get_physical_device_queue_family_properties(ctx.physical_device())
        };
        let valid_bits = families[ctx.queue_family() as usize].timestamp_valid_bits;
        Ok(Self {
            raw,
            capacity,
            period_ns: ctx.limits().timestamp_period as f64,
            valid_bits,
            ctx: ctx.clone(),
        })
    }

    pub fn capacity(&self) -> u32 {
        self.capacity
    }

    pub(crate) fn raw(&self) -> vk::QueryPool {
        self.raw
    }

    /// Reads the first `count` timestamps (waiting for them) in ticks.
    pub fn read_ticks(&self, count: u32) -> Result<Vec<u64>, GpuError> {
        let mut ticks = vec![0u64; count as usize];
        // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
        vk_check("vkGetQueryPoolResults", unsafe {
            self.ctx.device.get_query_pool_results(
                self.raw,
                0,
                &mut ticks,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        })?;
        Ok(ticks)
    }

    /// Milliseconds between two ticks read by `read_ticks`.
    pub fn elapsed_ms(&self, start: u64, end: u64) -> f64 {
        let mask = if self.valid_bits >= 64 {
            u64::MAX
        } else {
            (1u64 << self.valid_bits) - 1
        };
        let ticks = end.wrapping_sub(start) & mask;
        ticks as f64 * self.period_ns * 1e-6
    }
}

impl Drop for TimestampQueries {
    fn drop(&mut self) {
        // SAFETY: we own these handles, and every submission that used them has been waited for, so the device is done with them.
        unsafe { self.ctx.device.destroy_query_pool(self.raw, None) };
    }
}

/// A stage of a submission, timed by the timestamps around it.
pub type StageName = &'static str;

/// One submission's named timestamps: `start` writes the first, and each
/// `end` one more, naming the work since the previous. After the
/// submission, `read` gives each name's milliseconds (summed where a name
/// recurs, as a band's stages do). No stage is known by a slot number.
pub struct Timeline<'q> {
    queries: &'q TimestampQueries,
    names: Vec<StageName>,
}

impl<'q> Timeline<'q> {
    pub fn new(queries: &'q TimestampQueries) -> Self {
        Self {
            queries,
            names: Vec::new(),
        }
    }

    /// Resets the queries and stamps the start.
    pub fn start(&mut self, rec: &mut super::Recorder<'_>) {
        self.names.clear();
        rec.reset_queries(self.queries);
        rec.timestamp(self.queries, 0);
    }

    /// Stamps the end of the work recorded since the last stamp, `name`.
    pub fn end(&mut self, rec: &mut super::Recorder<'_>, name: StageName) {
        self.names.push(name);
        let slot = self.names.len() as u32;
        assert!(
            slot < self.queries.capacity(),
            "{name}: more stages than the {} timestamps",
            self.queries.capacity()
        );
        rec.timestamp(self.queries, slot);
    }

    /// The stages' times, once the submission has completed.
    pub fn read(&self) -> Result<StageMillis, GpuError> {
        let ticks = self.queries.read_ticks(self.names.len() as u32 + 1)?;
        let mut ms: Vec<(StageName, f64)> = Vec::new();
        for (i, name) in self.names.iter().enumerate() {
            let t = self.queries.elapsed_ms(ticks[i], ticks[i + 1]);
            match ms.iter_mut().find(|(n, _)| n == name) {
                Some((_, sum)) => *sum += t,
                None => ms.push((name, t)),
            }
        }
        Ok(StageMillis(ms))
    }
}

/// Milliseconds by stage name, in the order the stages first ran.
#[derive(Clone, Debug, Default)]
pub struct StageMillis(Vec<(StageName, f64)>);

impl StageMillis {
    /// The stage's milliseconds; 0 for a stage that did not run.
    pub fn ms(&self, name: StageName) -> f64 {
        self.0
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(0.0, |(_, t)| *t)
    }

    /// The sum over `names`.
    pub fn sum(&self, names: &[StageName]) -> f64 {
        names.iter().map(|n| self.ms(n)).sum()
    }
}
