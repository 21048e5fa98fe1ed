//! A flat plate broadside to the flow, the translating limit of the regime law
//! (`aero.coefficients = "regime"`, src/sim/aero.rs): its normal-force coefficient against
//! its aspect ratio, and the wing pair's aspect ratio it is read at. Compiled once into
//! `AeroParams::plate_cn90`.

use super::parts::WingModel;

/// Drag coefficient of a flat plate broadside to the flow (its normal-force coefficient at 90
/// deg) against its aspect ratio b/h: White, *Fluid Mechanics*, Table 7.3 (rectangular plates
/// normal to the flow, Re >= 1e4, after Hoerner 1965): 1.18 at 1, 1.2 at 5, 1.3 at 10, 1.5 at
/// 20, 2.0 for the infinite plate. Linear between the table's rows, and in 1/AR from 20 on.
pub fn plate_normal_cd(aspect_ratio: f64) -> f64 {
    const ROWS: [(f64, f64); 4] = [(1.0, 1.18), (5.0, 1.2), (10.0, 1.3), (20.0, 1.5)];
    const INFINITE: f64 = 2.0;
    let ar = aspect_ratio.max(ROWS[0].0);
    if let Some(w) = ROWS.windows(2).find(|w| ar <= w[1].0) {
        let ((a0, c0), (a1, c1)) = (w[0], w[1]);
        return c0 + (c1 - c0) * (ar - a0) / (a1 - a0);
    }
    let (a_last, c_last) = ROWS[ROWS.len() - 1];
    INFINITE + (c_last - INFINITE) * a_last / ar
}

/// The wing pair's aspect ratio as one plate in forward flight: (2 l6)^2 / (2 S), both wings
/// side by side across the narrow fuselage.
pub fn pair_aspect_ratio(w: &WingModel) -> f64 {
    2.0 * w.l6 * w.l6 / w.area
}
