//! Bytes to f64s for the targets: 8 bytes per value, every bit pattern
//! allowed (NaN payloads, ±inf, subnormals), zero-padded at the end.

/// `n` values from `data`.
pub fn floats<const N: usize>(data: &[u8], at: &mut usize) -> [f64; N] {
    core::array::from_fn(|_| {
        let mut b = [0u8; 8];
        for (i, x) in b.iter_mut().enumerate() {
            *x = data.get(*at + i).copied().unwrap_or(0);
        }
        *at += 8;
        f64::from_le_bytes(b)
    })
}

/// One byte.
pub fn byte(data: &[u8], at: &mut usize) -> u8 {
    let b = data.get(*at).copied().unwrap_or(0);
    *at += 1;
    b
}
