//! `timeseries.csv`: one row per controller period, written in shortest round-trip form and
//! read back bit for bit.

use std::fs::File;
use std::io::{BufRead, BufWriter, Write};
use std::path::Path;

use super::flush::FLUSH_BYTES;
use crate::closed_loop::Sample;
use crate::files::create_file;

/// Column header of `timeseries.csv`, units in the names. Row k: state at t_k, force over
/// [t_k, t_k + ΔtC].
/// The actuator columns are zero for a passive ring; `phase` is the controller's (0 inactive,
/// 1 approach, 2 contact) and `command_*` is u_k, applied from t_{k+1}; `actuator_force_*` is
/// the magnet force on the ring at t_k (coil current and ring position at t_k); `contact_steps`
/// counts the plant steps of [t_k, t_k + ΔtC] in which the contact carried load.
pub const CSV_HEADER: &str =
    "t_s,rotor_x_m,rotor_y_m,ring_x_m,ring_y_m,shaft_max_deflection_m,contact_force_n,stop_force_n,\
encoder_angle_rad,coil_current_x_a,coil_current_y_a,command_x_a,command_y_a,phase,contact_iterations,\
actuator_force_x_n,actuator_force_y_n,contact_steps";

/// The columns of [`CSV_HEADER`].
const CSV_COLUMNS: usize = {
    let (header, mut commas, mut i) = (CSV_HEADER.as_bytes(), 0, 0);
    while i < header.len() {
        commas += (header[i] == b',') as usize;
        i += 1;
    }
    commas + 1
};

/// Writes samples as CSV rows, buffered until [`Self::flush`]; floats in shortest round-trip
/// form (zmij, serde_json's own formatter: a fifth of the cost of `Display`), so two identical
/// runs give identical files.
pub struct TimeseriesWriter {
    out: BufWriter<File>,
    /// The row being formatted.
    row: String,
    floats: zmij::Buffer,
}

impl TimeseriesWriter {
    /// Creates the file and writes the header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        // Room for a flush's worth and one more row: the buffer never writes out by itself.
        let mut out = BufWriter::with_capacity(2 * FLUSH_BYTES, create_file(path)?);
        writeln!(out, "{CSV_HEADER}")?;
        out.flush()?;
        Ok(Self { out, row: String::with_capacity(512), floats: zmij::Buffer::new() })
    }

    /// Appends one row.
    pub fn write(&mut self, s: &Sample) -> std::io::Result<()> {
        let (f, c) = (&s.frame, &s.command);
        let floats = [
            f.t,
            f.rotor_x,
            f.rotor_y,
            f.ring_x,
            f.ring_y,
            s.shaft_deflection,
            s.contact_force,
            s.stop_force,
            f.encoder_angle,
            s.coil_current[0],
            s.coil_current[1],
            c.current_x,
            c.current_y,
        ];
        self.row.clear();
        for x in floats {
            self.row.push_str(self.floats.format(x));
            self.row.push(',');
        }
        let mut integers = itoa::Buffer::new();
        self.row.push_str(integers.format(c.phase));
        self.row.push(',');
        self.row.push_str(integers.format(s.contact_iterations));
        for x in s.actuator_force {
            self.row.push(',');
            self.row.push_str(self.floats.format(x));
        }
        self.row.push(',');
        self.row.push_str(integers.format(s.contact_steps));
        self.row.push('\n');
        self.out.write_all(self.row.as_bytes())
    }

    /// Bytes written since the last flush.
    pub fn unflushed(&self) -> usize {
        self.out.buffer().len()
    }

    /// Passes the rows written so far to the file.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// Flushes what was written.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// The samples of a `timeseries.csv` up to its last complete row: what a run recorded before it
/// stopped (a row cut by a kill has no line end and is left out).
pub fn read_timeseries(path: &Path) -> std::io::Result<Vec<Sample>> {
    timeseries_rows(path)?.collect()
}

/// The samples of a `timeseries.csv` one row at a time, as [`read_timeseries`] reads them, in
/// memory of one row however long the run was.
pub fn timeseries_rows(path: &Path) -> std::io::Result<impl Iterator<Item = std::io::Result<Sample>>> {
    let mut input = std::io::BufReader::new(crate::files::open_regular(path)?);
    let name = path.display().to_string();
    let bad = move |row: u64, what: &str| {
        std::io::Error::new(std::io::ErrorKind::InvalidData, format!("{name} row {row}: {what}"))
    };
    let mut line = String::new();
    input.read_line(&mut line)?;
    if line.trim_end() != CSV_HEADER {
        return Err(bad(0, "not a rubsim time series (header differs)"));
    }
    let mut k = 0;
    Ok(std::iter::from_fn(move || {
        line.clear();
        match input.read_line(&mut line) {
            Err(e) => Some(Err(e)),
            Ok(_) if !line.ends_with('\n') => None,
            Ok(_) => {
                k += 1;
                Some(parse_row(&line, k - 1).map_err(|what| bad(k, what)))
            }
        }
    })
    .scan(false, |failed, row| {
        // Nothing after the first error.
        (!std::mem::replace(failed, row.is_err())).then_some(row)
    }))
}

/// Row `k` (from 0) of `timeseries.csv` as a sample, or what is wrong with it.
fn parse_row(line: &str, k: u64) -> Result<Sample, &'static str> {
    let mut v = [0.0; CSV_COLUMNS];
    let mut fields = line.trim_end().split(',');
    for x in &mut v {
        *x = fields.next().ok_or("wrong number of columns")?.parse().map_err(|_| "not a number")?;
    }
    if fields.next().is_some() {
        return Err("wrong number of columns");
    }
    Ok(Sample {
        frame: protocol::SensorFrame {
            k,
            t: v[0],
            rotor_x: v[1],
            rotor_y: v[2],
            ring_x: v[3],
            ring_y: v[4],
            encoder_angle: v[8],
        },
        shaft_deflection: v[5],
        contact_force: v[6],
        stop_force: v[7],
        coil_current: [v[9], v[10]],
        actuator_force: [v[15], v[16]],
        command: protocol::ActuatorCommand { k, current_x: v[11], current_y: v[12], phase: v[13] as u64 },
        held: false,
        contact_iterations: v[14] as usize,
        contact_steps: v[17] as usize,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What the writer puts in `timeseries.csv`, `read_timeseries` gives back bit for bit, the
    /// actuator forces and the steps in contact of the last columns included.
    #[test]
    fn the_time_series_reads_back_what_was_written() {
        let samples: Vec<Sample> = (0..5u64)
            .map(|k| {
                let x = (k as f64 + 1.0) / 3.0;
                Sample {
                    frame: protocol::SensorFrame {
                        k,
                        t: k as f64 * 1e-4,
                        rotor_x: 1e-4 * x,
                        rotor_y: -2e-4 * x,
                        ring_x: 3e-5 * x,
                        ring_y: -4e-5 * x,
                        encoder_angle: 0.1 * x,
                    },
                    shaft_deflection: 5e-4 * x,
                    contact_force: 10.0 * x,
                    stop_force: 0.5 * x,
                    coil_current: [0.3 * x, -0.2 * x],
                    actuator_force: [123.456 * x, -1.0 / (7.0 * x)],
                    command: protocol::ActuatorCommand { k, current_x: 0.25 * x, current_y: -0.125 * x, phase: k % 3 },
                    held: false,
                    contact_iterations: k as usize * 7,
                    contact_steps: k as usize % 11,
                }
            })
            .collect();
        let dir = std::env::temp_dir().join(format!("rubsim-record-roundtrip-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("timeseries.csv");
        let mut writer = TimeseriesWriter::create(&path).unwrap();
        for s in &samples {
            writer.write(s).unwrap();
        }
        writer.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with(CSV_HEADER)
                && CSV_HEADER.ends_with(",actuator_force_x_n,actuator_force_y_n,contact_steps")
        );
        let back = read_timeseries(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(back, samples);
        let x = 5.0 / 3.0;
        assert_eq!(back[4].actuator_force, [123.456 * x, -1.0 / (7.0 * x)]);
        assert_eq!(back[4].contact_steps, 4);
    }

    /// A row cut by a kill (no line end) is left out; a row that is not numbers ends the rows
    /// with an error naming it, after the rows before it.
    #[test]
    fn the_rows_stop_at_a_cut_row_and_at_a_bad_one() {
        let dir = std::env::temp_dir().join(format!("rubsim-record-rows-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("timeseries.csv");
        let row = |t: f64| format!("{t}{}\n", ",0".repeat(CSV_COLUMNS - 1));
        let rows = |text: String| {
            std::fs::write(&path, text).unwrap();
            timeseries_rows(&path).unwrap().map(|r| r.map(|s| s.frame.t).map_err(|e| e.to_string())).collect::<Vec<_>>()
        };
        let cut = rows(format!("{CSV_HEADER}\n{}{}0.0002,1", row(0.0), row(1e-4)));
        assert_eq!(cut, vec![Ok(0.0), Ok(1e-4)]);
        let bad = rows(format!("{CSV_HEADER}\n{}{}{}", row(0.0), row(1e-4).replace(",0,", ",x,"), row(2e-4)));
        assert_eq!(bad.len(), 2, "{bad:?}");
        assert!(bad[1].as_ref().is_err_and(|e| e.ends_with("timeseries.csv row 2: not a number")), "{bad:?}");
        let short = rows(format!("{CSV_HEADER}\n0.0,1\n"));
        assert!(short[0].as_ref().is_err_and(|e| e.ends_with("row 1: wrong number of columns")), "{short:?}");
        std::fs::write(&path, "t,x\n").unwrap();
        assert!(timeseries_rows(&path).is_err_and(|e| e.to_string().contains("header differs")));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
