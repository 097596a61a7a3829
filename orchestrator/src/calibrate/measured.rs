//! A measured run (docs/calibration.md "The measured file"): a CSV with named columns, the
//! names of `timeseries.csv`, checked row by row and resampled to the controller's grid
//! t_k = k ΔtC, where the simulation's samples are.

use std::path::Path;

/// The columns a measured file must hold, as `timeseries.csv` names them. Every other column of
/// `timeseries.csv` is accepted; only the [`Channel`]s are used.
pub const REQUIRED: [&str; 3] = ["t_s", "rotor_x_m", "rotor_y_m"];

/// The channels the discrepancy compares (docs/calibration.md), besides the time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// Rotor centre x at the auxiliary bearing [m].
    RotorX,
    /// Rotor centre y [m].
    RotorY,
    /// Ring centre x [m].
    RingX,
    /// Ring centre y [m].
    RingY,
    /// Encoder angle φ [rad].
    Encoder,
    /// Contact force F_k [N].
    ContactForce,
}

impl Channel {
    /// Every channel, in column order.
    pub const ALL: [Channel; 6] =
        [Channel::RotorX, Channel::RotorY, Channel::RingX, Channel::RingY, Channel::Encoder, Channel::ContactForce];

    /// Its column name.
    pub fn column(self) -> &'static str {
        match self {
            Channel::RotorX => "rotor_x_m",
            Channel::RotorY => "rotor_y_m",
            Channel::RingX => "ring_x_m",
            Channel::RingY => "ring_y_m",
            Channel::Encoder => "encoder_angle_rad",
            Channel::ContactForce => "contact_force_n",
        }
    }

    /// Whether it is a position [m], compared sample by sample.
    pub fn is_position(self) -> bool {
        matches!(self, Channel::RotorX | Channel::RotorY | Channel::RingX | Channel::RingY)
    }
}

/// The time and the other columns of `timeseries.csv`, which are accepted and not compared.
const OTHER_COLUMNS: [&str; 12] = [
    "shaft_max_deflection_m",
    "stop_force_n",
    "coil_current_x_a",
    "coil_current_y_a",
    "command_x_a",
    "command_y_a",
    "phase",
    "contact_iterations",
    "actuator_force_x_n",
    "actuator_force_y_n",
    "contact_steps",
    "t_s",
];

/// Why a measured file was refused (bad input: exit code 2); each names the row (the file's
/// line number) and the column.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeasuredError {
    /// The file cannot be read.
    #[error("--measured {file}: {message}")]
    Unreadable {
        /// The file.
        file: String,
        /// What the file system said.
        message: String,
    },
    /// The header lacks a required column, names one twice, or names one we do not know.
    #[error("--measured {file}: line 1, column `{column}`: {rule}")]
    Header {
        /// The file.
        file: String,
        /// The column.
        column: String,
        /// The rule it breaks.
        rule: String,
    },
    /// A value breaks its rule.
    #[error("--measured {file}: line {line}, column `{column}` = {value:?}: {rule}")]
    Value {
        /// The file.
        file: String,
        /// 1-based line number.
        line: usize,
        /// The column.
        column: String,
        /// The value as written.
        value: String,
        /// The rule it breaks.
        rule: String,
    },
    /// The run is too short for what was asked of it.
    #[error("--measured {file}: {rule}")]
    TooShort {
        /// The file.
        file: String,
        /// What it lacks.
        rule: String,
    },
}

/// The measured run as read: its times and every channel it holds, in rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// CRC-32 of the file's text, for a calibration's identity.
    pub crc: String,
    /// Sample times [s], strictly increasing.
    pub t: Vec<f64>,
    /// (channel, its samples) for each channel the file holds, in [`Channel::ALL`] order.
    pub channels: Vec<(Channel, Vec<f64>)>,
}

/// The measured run on the grid t_k = k ΔtC, k = first … first + len − 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Resampled {
    /// The first period index k on the grid.
    pub first: u64,
    /// (channel, samples at t_k) as in [`Measured::channels`].
    pub channels: Vec<(Channel, Vec<f64>)>,
    /// What was done: taken as it is, or resampled from what spacing.
    pub note: String,
}

impl Resampled {
    /// Number of grid samples.
    pub fn len(&self) -> usize {
        self.channels.first().map_or(0, |(_, v)| v.len())
    }

    /// Whether it holds no sample.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The samples of `channel`, if measured.
    pub fn channel(&self, channel: Channel) -> Option<&[f64]> {
        self.channels.iter().find(|(c, _)| *c == channel).map(|(_, v)| v.as_slice())
    }
}

impl Measured {
    /// Reads and checks `path`: a header of known column names with the required ones, then
    /// rows of finite numbers, time strictly increasing, at least two rows.
    pub fn read(path: &Path) -> Result<Self, MeasuredError> {
        let file = path.display().to_string();
        let text = plant::files::read_text(path)
            .map_err(|e| MeasuredError::Unreadable { file: file.clone(), message: e.to_string() })?;
        Self::parse(&file, &text)
    }

    /// [`Measured::read`] of text already read; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Self, MeasuredError> {
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let header_error = |column: &str, rule: &str| MeasuredError::Header {
            file: file.into(),
            column: column.into(),
            rule: rule.into(),
        };
        let Some((_, header)) = lines.next() else { return Err(header_error("t_s", "the file is empty")) };
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        for (i, name) in names.iter().enumerate() {
            if names[..i].contains(name) {
                return Err(header_error(name, "is named twice"));
            }
            if !Channel::ALL.iter().any(|c| c.column() == *name) && !OTHER_COLUMNS.contains(name) {
                return Err(header_error(
                    name,
                    "is no column of a measured run (the names of timeseries.csv: t_s, rotor_x_m, rotor_y_m, ring_x_m, \
                     ring_y_m, encoder_angle_rad, contact_force_n, …)",
                ));
            }
        }
        if let Some(missing) = REQUIRED.iter().find(|r| !names.contains(r)) {
            return Err(header_error(missing, "is required (t_s, rotor_x_m and rotor_y_m)"));
        }
        let index = |name: &str| names.iter().position(|n| *n == name);
        let time = index("t_s").expect("required");
        let used: Vec<(Channel, usize)> =
            Channel::ALL.iter().filter_map(|&c| index(c.column()).map(|i| (c, i))).collect();
        let mut measured = Measured {
            crc: format!("{:08x}", crc32fast::hash(text.as_bytes())),
            t: Vec::new(),
            channels: used.iter().map(|&(c, _)| (c, Vec::new())).collect(),
        };
        for (n, line) in lines {
            let row = n + 1;
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                return Err(MeasuredError::Value {
                    file: file.into(),
                    line: row,
                    column: names[cells.len().min(names.len() - 1)].into(),
                    value: line.into(),
                    rule: format!("the row has {} cells, the header {}", cells.len(), names.len()),
                });
            }
            let number = |i: usize| -> Result<f64, MeasuredError> {
                let bad = |rule: &str| MeasuredError::Value {
                    file: file.into(),
                    line: row,
                    column: names[i].into(),
                    value: cells[i].into(),
                    rule: rule.into(),
                };
                let v: f64 = cells[i].parse().map_err(|_| bad("must be a number"))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(bad("must be finite"))
                }
            };
            let t = number(time)?;
            if t < 0.0 {
                return Err(MeasuredError::Value {
                    file: file.into(),
                    line: row,
                    column: "t_s".into(),
                    value: cells[time].into(),
                    rule: "must be ≥ 0: the run's clock starts at 0 (shift the file's times)".into(),
                });
            }
            if let Some(&last) = measured.t.last() {
                if t <= last {
                    return Err(MeasuredError::Value {
                        file: file.into(),
                        line: row,
                        column: "t_s".into(),
                        value: cells[time].into(),
                        rule: format!("time must increase: the row before is at {last} s"),
                    });
                }
            }
            measured.t.push(t);
            for ((_, i), (_, values)) in used.iter().zip(&mut measured.channels) {
                values.push(number(*i)?);
            }
        }
        if measured.t.len() < 2 {
            return Err(MeasuredError::TooShort {
                file: file.into(),
                rule: "a measured run needs at least two rows".into(),
            });
        }
        // An encoder that wraps (to [0, 2π) or (−π, π]) is unwrapped, so that interpolation and
        // the synchronous components see φ = ∫Ω dt as the model writes it.
        if let Some((_, phi)) = measured.channels.iter_mut().find(|(c, _)| *c == Channel::Encoder) {
            let mut turns = 0.0;
            for i in 1..phi.len() {
                let step = phi[i] + turns - phi[i - 1];
                if step < -std::f64::consts::PI {
                    turns += std::f64::consts::TAU;
                } else if step > std::f64::consts::PI {
                    turns -= std::f64::consts::TAU;
                }
                phi[i] += turns;
            }
        }
        Ok(measured)
    }

    /// The channel's samples, if the file holds it.
    pub fn channel(&self, channel: Channel) -> Option<&[f64]> {
        self.channels.iter().find(|(c, _)| *c == channel).map(|(_, v)| v.as_slice())
    }

    /// The run on the grid k ΔtC inside its span: taken as it is where every row already lies
    /// on the grid (to 1e-6 ΔtC), else linearly interpolated, and said so.
    pub fn resample(&self, dt_controller: f64) -> Resampled {
        let (t0, t1) = (self.t[0], *self.t.last().expect("two rows"));
        let on_grid = self.t.iter().enumerate().all(|(i, &t)| {
            let k0 = (t0 / dt_controller).round();
            (t - (k0 + i as f64) * dt_controller).abs() <= 1e-6 * dt_controller
        });
        if on_grid {
            let first = (t0 / dt_controller).round() as u64;
            let note =
                format!("{} rows on the ΔtC = {dt_controller} s grid from t = {t0} s: taken as they are", self.t.len());
            return Resampled { first, channels: self.channels.clone(), note };
        }
        let first = (t0 / dt_controller - 1e-9).ceil().max(0.0) as u64;
        let last = (t1 / dt_controller + 1e-9).floor() as u64;
        let grid: Vec<f64> = (first..=last).map(|k| k as f64 * dt_controller).collect();
        let mut channels: Vec<(Channel, Vec<f64>)> =
            self.channels.iter().map(|(c, _)| (*c, Vec::with_capacity(grid.len()))).collect();
        let mut j = 0;
        for &t in &grid {
            while j + 2 < self.t.len() && self.t[j + 1] < t {
                j += 1;
            }
            let f = ((t - self.t[j]) / (self.t[j + 1] - self.t[j])).clamp(0.0, 1.0);
            for ((_, source), (_, target)) in self.channels.iter().zip(&mut channels) {
                target.push(source[j] + f * (source[j + 1] - source[j]));
            }
        }
        let spacing: Vec<f64> = self.t.windows(2).map(|w| w[1] - w[0]).collect();
        let (lo, hi) = spacing.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &d| (lo.min(d), hi.max(d)));
        let note = format!(
            "{} rows from t = {t0} s to {t1} s, spacing {lo:.6e} … {hi:.6e} s, off the ΔtC grid: resampled linearly to \
             {} samples at k ΔtC, ΔtC = {dt_controller} s",
            self.t.len(),
            grid.len()
        );
        Resampled { first, channels, note }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refused(text: &str) -> String {
        Measured::parse("m.csv", text).unwrap_err().to_string()
    }

    /// Each class of bad file names its line and column.
    #[test]
    fn bad_files_name_the_row_and_the_column() {
        let ok = "t_s,rotor_x_m,rotor_y_m\n0.0,0,0\n0.0001,1e-6,2e-6\n";
        assert!(Measured::parse("m.csv", ok).is_ok());
        assert!(refused("t_s,rotor_x_m\n0,0\n1,1\n").contains("column `rotor_y_m`: is required"));
        assert!(refused("t_s,rotor_x_m,rotor_y_m,rotor_z_m\n").contains("column `rotor_z_m`: is no column"));
        assert!(refused("t_s,rotor_x_m,rotor_x_m,rotor_y_m\n").contains("column `rotor_x_m`: is named twice"));
        let nan = refused("t_s,rotor_x_m,rotor_y_m\n0,0,0\n0.0001,NaN,0\n");
        assert!(nan.contains("line 3, column `rotor_x_m` = \"NaN\": must be finite"), "{nan}");
        let word = refused("t_s,rotor_x_m,rotor_y_m\n0,0,0\n0.0001,0,x\n");
        assert!(word.contains("line 3, column `rotor_y_m` = \"x\": must be a number"), "{word}");
        let back = refused("t_s,rotor_x_m,rotor_y_m\n0.0002,0,0\n0.0001,0,0\n");
        assert!(back.contains("line 3, column `t_s` = \"0.0001\": time must increase"), "{back}");
        assert!(refused("t_s,rotor_x_m,rotor_y_m\n0,0,0\n").contains("at least two rows"));
        assert!(refused("").contains("the file is empty"));
        assert!(refused("t_s,rotor_x_m,rotor_y_m\n0,0\n").contains("line 2"));
        let early = refused("t_s,rotor_x_m,rotor_y_m\n-0.01,0,0\n0,0,0\n");
        assert!(early.contains("line 2, column `t_s` = \"-0.01\": must be ≥ 0"), "{early}");
    }

    /// A wrapped encoder is unwrapped: φ keeps growing through 2π.
    #[test]
    fn a_wrapped_encoder_is_unwrapped() {
        let rows: String = (0..100)
            .map(|k| format!("{},0,0,{}\n", k as f64 * 1e-4, (k as f64 * 0.5).rem_euclid(std::f64::consts::TAU)))
            .collect();
        let m = Measured::parse("m.csv", &format!("t_s,rotor_x_m,rotor_y_m,encoder_angle_rad\n{rows}")).unwrap();
        for (k, phi) in m.channel(Channel::Encoder).unwrap().iter().enumerate() {
            assert!((phi - k as f64 * 0.5).abs() < 1e-12, "{k}: {phi}");
        }
    }

    /// Rows on the grid are taken bit for bit; offset, non-uniform rows are interpolated, which
    /// a linear signal survives exactly.
    #[test]
    fn resampling_keeps_the_grid_and_interpolates_off_it() {
        let dt = 1e-4;
        let on: String = (0..50).map(|k| format!("{},{},{}\n", k as f64 * dt, k as f64 * 1e-6, -(k as f64))).collect();
        let m = Measured::parse("m.csv", &format!("t_s,rotor_x_m,rotor_y_m\n{on}")).unwrap();
        let r = m.resample(dt);
        assert_eq!((r.first, r.len()), (0, 50));
        assert!(r.note.contains("taken as they are"), "{}", r.note);
        assert_eq!(r.channel(Channel::RotorX).unwrap(), m.channel(Channel::RotorX).unwrap());
        // Offset by 0.37 ΔtC and jittered: x = 3 t is linear, so the grid values are exact.
        let off: String = (0..50)
            .map(|i| {
                let t = (i as f64 + 0.37 + 0.2 * ((i * 7) % 3) as f64) * dt;
                format!("{t},{},{}\n", 3.0 * t, 0.0)
            })
            .collect();
        let m = Measured::parse("m.csv", &format!("t_s,rotor_x_m,rotor_y_m\n{off}")).unwrap();
        let r = m.resample(dt);
        assert!(r.note.contains("resampled linearly"), "{}", r.note);
        for (i, x) in r.channel(Channel::RotorX).unwrap().iter().enumerate() {
            let t = (r.first + i as u64) as f64 * dt;
            assert!((x - 3.0 * t).abs() < 1e-15, "{i}: {x} against {}", 3.0 * t);
        }
    }
}
