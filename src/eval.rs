//! `mechlab eval` — placeholder until the kinematics work lands.

/// Arguments of `mechlab eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    /// Model name.
    pub model: String,
}

/// Evaluates the model (not implemented yet).
pub fn run(_args: &EvalArgs) -> anyhow::Result<serde_json::Value> {
    anyhow::bail!("eval is not implemented yet")
}
