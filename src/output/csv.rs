//! A run's samples as CSV: one row per sample, columns named with their units.

use super::files::write_atomic;
use crate::sim::Sample;
use std::path::Path;

/// A CSV column: its name with its unit, and how a sample gives its value.
pub type Column = (&'static str, fn(&Sample) -> f64);

/// The CSV columns: name with unit, and how each is read from a sample.
pub const COLUMNS: &[Column] = &[
    ("t_s", |s| s.t),
    ("crank_deg", |s| s.crank.to_degrees()),
    ("turns_left", |s| s.turns_left),
    ("band_torque_nm", |s| s.band_torque),
    ("slider_mm", |s| s.slider * 1e3),
    ("theta_a_deg", |s| s.mean_theta_a().to_degrees()),
    ("theta_a_left_deg", |s| s.theta_a[0].to_degrees()),
    ("theta_a_right_deg", |s| s.theta_a[1].to_degrees()),
    ("theta_b_deg", |s| s.theta_b[0].to_degrees()),
    ("theta_c_deg", |s| s.theta_c[0].to_degrees()),
    ("theta_d_deg", |s| s.theta_d.to_degrees()),
    ("feather_left_deg", |s| s.feather[0].to_degrees()),
    ("feather_right_deg", |s| s.feather[1].to_degrees()),
    ("aoa_r2_left_deg", |s| s.aoa_r2[0].to_degrees()),
    ("aoa_r2_right_deg", |s| s.aoa_r2[1].to_degrees()),
    ("reynolds", |s| s.reynolds),
    ("lift_left_n", |s| s.lift_n[0]),
    ("lift_right_n", |s| s.lift_n[1]),
    ("drag_left_n", |s| s.drag_n[0]),
    ("drag_right_n", |s| s.drag_n[1]),
    ("aero_force_x_n", |s| s.aero_force[0]),
    ("aero_force_y_n", |s| s.aero_force[1]),
    ("aero_force_z_n", |s| s.aero_force[2]),
    ("aero_moment_a_left_nm", |s| s.aero_moment[0]),
    ("aero_moment_a_right_nm", |s| s.aero_moment[1]),
    ("aero_pitch_nm", |s| s.aero_pitch),
    ("hold_pitch_nm", |s| s.hold_pitch),
    ("m_drag_nm", |s| s.m_drag),
    ("m_abdomen_nm", |s| s.m_abdomen),
    ("m_total_nm", |s| s.m_total),
    ("com_x_m", |s| s.com[0]),
    ("com_y_m", |s| s.com[1]),
    ("com_z_m", |s| s.com[2]),
    ("vel_x_m_s", |s| s.com_vel[0]),
    ("vel_y_m_s", |s| s.com_vel[1]),
    ("vel_z_m_s", |s| s.com_vel[2]),
    ("roll_deg", |s| s.rpy[0].to_degrees()),
    ("pitch_deg", |s| s.rpy[1].to_degrees()),
    ("yaw_deg", |s| s.rpy[2].to_degrees()),
    ("path_roll_deg", |s| s.path_attitude[0].to_degrees()),
    ("path_pitch_deg", |s| s.path_attitude[1].to_degrees()),
    ("path_yaw_deg", |s| s.path_attitude[2].to_degrees()),
    ("kinetic_j", |s| s.kinetic),
    ("gravity_potential_j", |s| s.gravity_potential),
    ("spring_potential_j", |s| s.spring_potential),
    ("band_work_j", |s| s.band_work),
    ("aero_work_j", |s| s.aero_work),
    ("loss_work_j", |s| s.loss_work),
    ("loop_drift_um", |s| s.loop_drift * 1e6),
    ("slider_f1_n", |s| s.slider_f1),
    ("slider_f2_n", |s| s.slider_f2),
    ("slider_f3_n", |s| s.slider_f3),
];

/// The CSV header line.
pub fn csv_header() -> String {
    COLUMNS.iter().map(|c| c.0).collect::<Vec<_>>().join(",")
}

/// One CSV row; a quantity that does not exist in the run (theta_D without an abdomen) is
/// left empty.
pub fn csv_row(s: &Sample) -> String {
    let cells: Vec<String> = COLUMNS
        .iter()
        .map(|(_, f)| {
            let v = f(s);
            if v.is_finite() {
                v.to_string()
            } else {
                String::new()
            }
        })
        .collect();
    cells.join(",")
}

/// Writes the samples as CSV.
pub fn write_csv(path: &Path, samples: &[Sample]) -> std::io::Result<()> {
    write_atomic(path, |f| {
        writeln!(f, "{}", csv_header())?;
        for s in samples {
            writeln!(f, "{}", csv_row(s))?;
        }
        Ok(())
    })
}
