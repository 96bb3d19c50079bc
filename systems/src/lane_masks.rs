//! Lane masks and bit counts for the SIMD paths of several stages (Rasterization's depth
//! tests, Shading's row blocks and edge listing): four lanes chosen by the bits of a 4-bit
//! mask.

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

/// For each 4-bit mask, the position of each lane's entry among the set lanes before it
/// (the exclusive prefix count).
pub(crate) const BEFORE: [[i32; 4]; 16] = LANE_TABLES.0;

/// For each 4-bit mask, its set lanes in order, then its first set lane again (lane 0 for
/// no lane): the lanes to gather so that the set ones come first (a compress).
pub(crate) const SET_LANES: [[u8; 4]; 16] = LANE_TABLES.1;

/// [`BEFORE`] and [`SET_LANES`], built in one pass over the masks.
const LANE_TABLES: ([[i32; 4]; 16], [[u8; 4]; 16]) = {
    let (mut before, mut set) = ([[0; 4]; 16], [[0; 4]; 16]);
    let mut bits = 0;
    while bits < 16 {
        let (mut k, mut n) = (0, 0);
        while k < 4 {
            before[bits][k] = n as i32;
            if (bits >> k) & 1 != 0 {
                set[bits][n] = k as u8;
                n += 1;
            }
            k += 1;
        }
        while n < 4 {
            set[bits][n] = set[bits][0];
            n += 1;
        }
        bits += 1;
    }
    (before, set)
};
