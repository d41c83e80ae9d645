//! Emitters: askama templates fed by view structs built from [`crate::plan::Plan`].
//! Templates print; they do not compute.

pub mod c;
pub mod literal;
pub mod st;
