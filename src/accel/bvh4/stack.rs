//! Traversal stacks: what a closest-hit or any-hit walk keeps of the children it
//! will come back to.

use super::STACK;
use arrayvec::ArrayVec;

/// The stack of shallow trees (depth ≤ 9: up to 4⁹ leaves, anything to a few hundred
/// thousand triangles): an array zeroed per ray, which for so few entries is a few
/// stores (at 32 entries and its length, 264 bytes, the compiler made it a `memset`
/// call) and fewer instructions than an `ArrayVec`.
pub(super) const SHALLOW_STACK: usize = 30;

/// The stack of the trees that traversal does not prefetch: they fit in the first-level
/// cache and are at most five levels deep (`3 × depth + 1` entries; the course's meshes
/// up to bunny_200), and zeroing 16 entries rather than [`SHALLOW_STACK`] saves half
/// the stores per ray.
pub(super) const SMALL_STACK: usize = 16;

/// The stack of deeper trees: an `ArrayVec`, whose storage starts uninitialised.
/// Zeroing an array of [`STACK`] entries per ray was a 1 KiB `memset`: without it the
/// 2.56M subdivided mesh's primary rays are 6–16 % faster (README, "Deep trees' stacks
/// start uninitialised"). Leaving an array uninitialised by hand needs `unsafe`, which
/// this crate forbids.
pub(in crate::accel) type Stack<T> = ArrayVec<T, STACK>;

/// What traversal needs of a stack: it never holds more than the tree's
/// `stack_need` entries, which `Plan::finish` checked against [`STACK`].
pub(super) trait TraversalStack<T> {
    /// A stack holding nothing.
    fn empty() -> Self;
    /// Puts `entry` on top.
    fn push_entry(&mut self, entry: T);
    /// Takes the top entry, if any.
    fn pop_entry(&mut self) -> Option<T>;
}

impl<T> TraversalStack<T> for Stack<T> {
    #[inline(always)]
    fn empty() -> Self {
        ArrayVec::new()
    }
    #[inline(always)]
    fn push_entry(&mut self, entry: T) {
        self.push(entry);
    }
    #[inline(always)]
    fn pop_entry(&mut self) -> Option<T> {
        self.pop()
    }
}

/// A zeroed array of `N` entries and its length.
pub(super) struct ShallowStack<T, const N: usize> {
    entries: [T; N],
    len: usize,
}

impl<T: Copy + Default, const N: usize> TraversalStack<T> for ShallowStack<T, N> {
    #[inline(always)]
    fn empty() -> Self {
        ShallowStack { entries: [T::default(); N], len: 0 }
    }
    #[inline(always)]
    fn push_entry(&mut self, entry: T) {
        self.entries[self.len] = entry;
        self.len += 1;
    }
    #[inline(always)]
    fn pop_entry(&mut self) -> Option<T> {
        self.len = self.len.checked_sub(1)?;
        Some(self.entries[self.len])
    }
}
