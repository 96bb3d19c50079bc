//! Lane masks and bit counts for the SIMD paths of several stages (Rasterization's depth
//! tests, Shading's row blocks): four lanes chosen by the bits of a 4-bit mask.

use wide::f32x4;

/// Bits set in each 4-bit lane mask (the baseline x86-64 target has no `popcnt`, and
/// `count_ones` is a dozen instructions without it).
pub(crate) const BITS_SET: [u8; 16] = [0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4];

/// All-ones lanes where bit `k` of `bits` is set.
#[inline(always)]
pub(crate) fn lane_mask(bits: u32) -> f32x4 {
    const MASKS: [[u32; 4]; 16] = {
        let mut masks = [[0; 4]; 16];
        let mut bits = 0;
        while bits < 16 {
            let mut k = 0;
            while k < 4 {
                if bits & (1 << k) != 0 {
                    masks[bits][k] = u32::MAX;
                }
                k += 1;
            }
            bits += 1;
        }
        masks
    };
    bytemuck::cast(MASKS[bits as usize & 15])
}
