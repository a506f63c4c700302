//! What the reconstruction examples share: the parameters they run with.

use anyhow::{bail, Context, Result};
use tetto::params::JobParams;
use tetto::recon::regularize::Regularization;
use tetto::recon::Params;

/// The library's defaults, changed by two environment variables:
/// - `RECON_PARAMS='{"plane_min_area_m2": 1.0}'`: overrides of the reconstruction
///   parameters, checked as job parameters are (the `recon` keys of
///   `tetto reprocess --params`), so a sweep runs exactly what a job would;
/// - `RECON_REGULARIZATION=snap|qp`, which is not a job parameter.
pub fn recon_params_from_env() -> Result<Params> {
    let mut params = match std::env::var("RECON_PARAMS") {
        Err(_) => Params::default(),
        Ok(text) => {
            let recon: serde_json::Value = serde_json::from_str(&text)
                .with_context(|| format!("RECON_PARAMS={text:?}: not JSON"))?;
            let overrides = serde_json::json!({ "recon": recon });
            JobParams::from_overrides(Some(&overrides))
                .with_context(|| format!("RECON_PARAMS={text:?}"))?
                .recon
        }
    };
    if let Ok(name) = std::env::var("RECON_REGULARIZATION") {
        params.plane_regularization = match Regularization::parse(&name) {
            Some(r) => r,
            None => bail!("RECON_REGULARIZATION={name:?}: expected snap or qp"),
        };
    }
    Ok(params)
}
