//! Scene overrides: set fields of a scene's TOML text by path before it is
//! parsed (sweeps and studies vary a base scene this way).
//!
//! Not built yet; arrives with the sweep work.
