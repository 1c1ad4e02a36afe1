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
        let raw = vk_check("vkCreateQueryPool", unsafe {
            ctx.device.create_query_pool(&info, None)
        })?;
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
        unsafe { self.ctx.device.destroy_query_pool(self.raw, None) };
    }
}
