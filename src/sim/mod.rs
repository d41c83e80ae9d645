//! Signal simulator (cam profiles, AR noise, portable RNG). Filled in by its own change.
