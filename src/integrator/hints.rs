//! Where each light's last shadow ray was blocked, tried first by the next.

/// Per light and recursion depth, the triangle block that blocked the last shadow ray
/// (`u32::MAX`, none, if it was not blocked): neighbouring pixels' shadow rays usually
/// meet the same occluder, so it is tried before the BVH. One per worker, reused across
/// its pixels, and allocated once ([`super::Integrator::hints`]) so that no ray
/// allocates.
#[derive(Debug, Clone, Default)]
pub struct OccluderHints {
    blocks: Vec<u32>,
    /// The slot of any light or depth beyond `blocks` (hints sized for another world).
    spare: u32,
}

/// Depths with hints of their own; deeper bounces share the last.
const HINT_DEPTHS: usize = 4;

impl OccluderHints {
    /// Empty hints for `lights` lights.
    pub fn new(lights: usize) -> Self {
        OccluderHints { blocks: vec![u32::MAX; lights * HINT_DEPTHS], spare: u32::MAX }
    }

    #[inline]
    pub(super) fn slot(&mut self, light: usize, depth: u32) -> &mut u32 {
        let i = light * HINT_DEPTHS + (depth as usize).min(HINT_DEPTHS - 1);
        self.blocks.get_mut(i).unwrap_or(&mut self.spare)
    }
}
