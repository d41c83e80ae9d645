//! C function blocks. Filled in by its own change.
