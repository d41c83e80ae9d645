//! The two PLC float types behind one trait, so the native blocks are written once.

use std::fmt::{Debug, Display};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// IEC REAL (`f32`) or LREAL (`f64`). Every operation is the IEEE operation of that width:
/// no fused multiply-add, no reassociation (Rust never does either implicitly).
pub trait Real:
    Copy
    + Debug
    + Display
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + 'static
{
    /// 0.0
    const ZERO: Self;
    /// 1.0
    const ONE: Self;
    /// The largest finite value; `abs(x) <= MAX` is the finiteness test every target writes.
    const MAX: Self;
    /// The IEC type name.
    const ST_NAME: &'static str;
    /// Rounds an f64 to this type (round to nearest even).
    fn from_f64(x: f64) -> Self;
    /// Widens to f64 (exact).
    fn to_f64(self) -> f64;
    /// Correctly rounded square root.
    fn sqrt(self) -> Self;
    /// Clears the sign bit.
    fn abs(self) -> Self;
    /// The bit pattern, zero-extended to 64 bits.
    fn bits(self) -> u64;
    /// True when finite, written as the generated code writes it.
    fn is_ok(self) -> bool {
        self.abs() <= Self::MAX
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const MAX: Self = f64::MAX;
    const ST_NAME: &'static str = "LREAL";
    fn from_f64(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn abs(self) -> Self {
        f64::abs(self)
    }
    fn bits(self) -> u64 {
        self.to_bits()
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const MAX: Self = f32::MAX;
    const ST_NAME: &'static str = "REAL";
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    fn abs(self) -> Self {
        f32::abs(self)
    }
    fn bits(self) -> u64 {
        self.to_bits() as u64
    }
}
