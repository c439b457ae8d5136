//! The `[gas]` scene section.

use serde::Deserialize;

/// Gas through the burden.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GasSpec {}
