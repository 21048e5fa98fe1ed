//! Writing results: CSV time series with named, unit-carrying columns; files are written to a
//! temporary name and renamed when complete, so no half-written file is left under the final name.

use crate::probe::Sample;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The CSV header: one column per quantity, unit in the name.
pub const CSV_HEADER: &str = "t_s,crank_deg,turns_left,band_torque_nm,slider_mm,theta_a_deg,theta_a_left_deg,theta_a_right_deg,theta_b_deg,theta_c_deg,theta_d_deg,feather_left_deg,feather_right_deg,drag_torque_nm,kinetic_j,gravity_potential_j,spring_potential_j,band_work_j,drag_work_j,loop_drift_um";

pub fn csv_row(s: &Sample) -> String {
    let d = f64::to_degrees;
    format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        s.t,
        d(s.crank),
        s.turns_left,
        s.band_torque,
        s.slider * 1e3,
        d(s.mean_theta_a()),
        d(s.theta_a[0]),
        d(s.theta_a[1]),
        d(s.theta_b[0]),
        d(s.theta_c[0]),
        if s.theta_d.is_finite() {
            d(s.theta_d).to_string()
        } else {
            String::new()
        },
        d(s.feather[0]),
        d(s.feather[1]),
        s.drag_torque[0],
        s.kinetic,
        s.gravity_potential,
        s.spring_potential,
        s.band_work,
        s.drag_work,
        s.loop_drift * 1e6,
    )
}

/// Writes `contents` to `path` atomically: a temporary file in the same folder, then a rename.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let tmp = temp_name(path);
    let result = (|| {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        write(&mut f)?;
        f.flush()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn temp_name(path: &Path) -> PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(format!(".tmp{}", std::process::id()));
    path.with_file_name(name)
}

/// Writes the samples as CSV.
pub fn write_csv(path: &Path, samples: &[Sample]) -> std::io::Result<()> {
    write_atomic(path, |f| {
        writeln!(f, "{CSV_HEADER}")?;
        for s in samples {
            writeln!(f, "{}", csv_row(s))?;
        }
        Ok(())
    })
}
