//! Keeping a vector's allocation between frames when its elements borrow the frame's data
//! (references into asset stores or output buffers), so that a stage's per-frame lists
//! cost no allocation once they have reached their size.
//!
//! A `Local<Vec<T<'static>>>` holds the allocation, always empty, between frames;
//! [`recycle`] turns it into a `Vec<T<'frame>>` at the start of the frame and back at the
//! end. Both are the same type up to lifetimes, so the standard library's in-place
//! collection keeps the allocation (no element is ever moved: the vector is empty).

/// An empty vector of `U` with `v`'s allocation (`T` and `U` of one size and alignment,
/// e.g. the same type with other lifetimes). Safe whatever the types: where they do not
/// match, the result is a new empty vector.
pub fn recycle<T, U>(mut v: Vec<T>) -> Vec<U> {
    v.clear();
    v.into_iter()
        .map(|_| unreachable!("the vector is empty"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_allocation_survives_a_change_of_lifetime() {
        let data = [1u32, 2, 3];
        let mut refs: Vec<&u32> = Vec::with_capacity(64);
        refs.extend(data.iter());
        let ptr = refs.as_ptr() as usize;
        let kept: Vec<&'static u32> = recycle(refs);
        assert_eq!((kept.len(), kept.capacity()), (0, 64));
        assert_eq!(kept.as_ptr() as usize, ptr);
        let back: Vec<&u32> = recycle(kept);
        assert_eq!(back.capacity(), 64);
    }
}
