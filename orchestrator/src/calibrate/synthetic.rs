//! A synthetic measurement from a recorded run (`rubsim calibrate RUN --synthesize`,
//! docs/calibration.md "Synthetic measurements"): the run's sensor channels delayed by the
//! sensors' delay and with white Gaussian noise on the positions, seeded, so that what a
//! calibration recovers can be checked against the values the run was made with.

use std::path::Path;

use crate::study::SplitMix64;

/// The columns written, as a measured file takes them.
const COLUMNS: [&str; 7] =
    ["t_s", "rotor_x_m", "rotor_y_m", "ring_x_m", "ring_y_m", "encoder_angle_rad", "contact_force_n"];

/// The synthetic measurement of the run in `run_dir` as CSV text: each channel at t_k is the
/// run's at t_k − `delay` (linearly between rows; the first row before the run), and each
/// position has noise of standard deviation `noise` [m] added, drawn from `seed`.
pub fn synthesize(run_dir: &Path, noise: f64, delay: f64, seed: u64) -> Result<String, String> {
    let path = run_dir.join("timeseries.csv");
    let rows: Vec<[f64; 7]> = plant::record::timeseries_rows(&path)
        .and_then(|rows| {
            rows.map(|r| {
                r.map(|x| {
                    let f = x.frame;
                    [f.t, f.rotor_x, f.rotor_y, f.ring_x, f.ring_y, f.encoder_angle, x.contact_force]
                })
            })
            .collect()
        })
        .map_err(|e| format!("{}: {e}", path.display()))?;
    if rows.len() < 2 {
        return Err(format!("{}: fewer than two rows", path.display()));
    }
    let dt = rows[1][0] - rows[0][0];
    let mut rng = SplitMix64(seed);
    let mut out = COLUMNS.join(",") + "\n";
    for (k, row) in rows.iter().enumerate() {
        let tau = (k as f64 - delay / dt).max(0.0);
        let (i, f) = (tau.floor() as usize, tau - tau.floor());
        let j = (i + 1).min(rows.len() - 1);
        let cells: Vec<String> = (0..7)
            .map(|c| {
                if c == 0 {
                    return format!("{:?}", row[0]);
                }
                let v = rows[i][c] + f * (rows[j][c] - rows[i][c]);
                let noisy = if (1..=4).contains(&c) { v + noise * rng.normal() } else { v };
                format!("{noisy:?}")
            })
            .collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    Ok(out)
}
