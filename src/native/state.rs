//! Whole-instance state as (ST path, bit pattern) pairs, for bit-exact comparison across targets.

/// Appends every persistent variable of an instance (not VAR_TEMP, not constants) under `prefix`,
/// named as the generated ST names it (`Oriv.P[0,1]`). Values are bit patterns: REAL/LREAL by
/// `to_bits()`, integers sign-extended to 64 bits, BOOL as 0/1.
pub trait Dump {
    /// Appends the state.
    fn dump(&self, prefix: &str, out: &mut Vec<(String, u64)>);
}
