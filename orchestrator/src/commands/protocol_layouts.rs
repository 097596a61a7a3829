//! `rubsim protocol-layouts` (hidden): the shared-memory payloads' layouts (sizes, field
//! offsets, iceoryx2 type names) and the protocol version as JSON, for a peer in another
//! language to check its own against.

use anyhow::Context;

use crate::failure::Failure;

/// Prints the layouts.
pub fn run() -> Result<(), Failure> {
    let json = serde_json::to_string_pretty(&protocol::layout::all()).context("the layouts serialise")?;
    println!("{json}");
    Ok(())
}
