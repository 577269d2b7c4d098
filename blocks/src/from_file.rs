//! `from_file`: measured data from a CSV file as signals, like Simulink's From File / From
//! Spreadsheet with a time column.
//!
//! The file is read once, when the diagram is loaded (a header row of column names, then rows
//! of numbers; the time column strictly increasing, checked with the file's line). Every data
//! time inside the run is a breakpoint, so the solver lands on each one: the `zoh` jumps and
//! the `linear` corners are never inside a step. As for the other sources, the segment is a
//! mode chosen from `t` in `update_mode` (never by comparing `t` in `output`).

use std::path::{Path, PathBuf};

use blocksim_engine::block::{Block, LinearModel, Ports};
use blocksim_engine::registry::{BlockArgs, BlockType, BuildError, ParamDoc, ParamKind, Registry};

use crate::util::{ports_owned, static_model};

/// Register `from_file`.
pub(crate) fn register(registry: &mut Registry) {
    registry.register(FROM_FILE);
}

pub(crate) static FROM_FILE: BlockType = BlockType {
    name: "from_file",
    summary: "Signals from a CSV file: a time column and value columns, one output per value column (named by its header), interpolated between the data times, which are breakpoints.",
    inputs: "none",
    outputs: "one per value column, named by the column header, in file order",
    params: &[
        ParamDoc {
            name: "file",
            kind: ParamKind::Text,
            default: None,
            doc: "The CSV file, relative to the diagram file: a header row of names, then rows of numbers separated by commas.",
        },
        ParamDoc {
            name: "time",
            kind: ParamKind::Text,
            default: Some("t"),
            doc: "The name of the time column; its values must be finite and strictly increasing.",
        },
        ParamDoc {
            name: "columns",
            kind: ParamKind::Text,
            default: Some("every column but the time column"),
            doc: "The value columns to output, as comma-separated header names (\"y, u\")",
        },
        ParamDoc {
            name: "interpolation",
            kind: ParamKind::Text,
            default: Some("linear"),
            doc: "\"linear\" (between data points) or \"zoh\" (each value held until the next data time).",
        },
        ParamDoc {
            name: "extrapolation",
            kind: ParamKind::Text,
            default: Some("hold"),
            doc: "Before the first and after the last data time: \"hold\" (the end value), \"zero\" or \"linear\" (the end segment's line; with zoh, hold).",
        },
    ],
    build: build_from_file,
};

/// How values between data times are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataInterpolation {
    /// `"linear"`: the straight line between the data points on either side of `t` (a corner
    /// at every data time).
    Linear,
    /// `"zoh"`: the value at the last data time at or before `t` (a jump at every data time).
    Zoh,
}

/// How values outside the data times are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataExtrapolation {
    /// `"hold"`: the first value before the first data time, the last after the last.
    Hold,
    /// `"zero"`: 0 outside the data times.
    Zero,
    /// `"linear"`: the line of the first or last segment continued (with `zoh`
    /// interpolation, the same as `Hold`).
    Linear,
}

/// `from_file`. The mode `segment` is the number of data times at or before `t`.
#[derive(Clone, Debug)]
pub struct FromFile {
    names: Vec<String>,
    times: Vec<f64>,
    /// `values[c][k]`: column `c` at `times[k]`.
    values: Vec<Vec<f64>>,
    interpolation: DataInterpolation,
    extrapolation: DataExtrapolation,
    segment: usize,
}

fn read_error(file: &Path, line: Option<usize>, message: String) -> BuildError {
    let at = match line {
        Some(l) => format!("{}:{l}", file.display()),
        None => file.display().to_string(),
    };
    BuildError::param("file", format!("{at}: {message}"))
}

impl FromFile {
    /// Parse CSV `text` (from `file`, for messages).
    pub fn parse(
        file: &Path,
        text: &str,
        time: &str,
        columns: Option<&str>,
        interpolation: DataInterpolation,
        extrapolation: DataExtrapolation,
    ) -> Result<FromFile, BuildError> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty());
        let Some((_, header)) = lines.next() else {
            return Err(read_error(
                file,
                None,
                "the file is empty: it needs a header row of column names and rows of numbers"
                    .into(),
            ));
        };
        let header: Vec<&str> = header.split(',').map(str::trim).collect();
        let find = |name: &str| {
            header.iter().position(|h| *h == name).ok_or_else(|| {
                read_error(
                    file,
                    Some(1),
                    format!("no column `{name}`; the columns are {}", header.join(", ")),
                )
            })
        };
        let t_col = find(time)?;
        let wanted: Vec<usize> = match columns {
            Some(list) => list
                .split(',')
                .map(str::trim)
                .map(find)
                .collect::<Result<_, _>>()?,
            None => (0..header.len()).filter(|&c| c != t_col).collect(),
        };
        if wanted.is_empty() {
            return Err(read_error(
                file,
                Some(1),
                "no value column: the file has only the time column".into(),
            ));
        }
        let mut times = Vec::new();
        let mut values = vec![Vec::new(); wanted.len()];
        let mut last_line = 0;
        for (line, row) in lines {
            let cells: Vec<&str> = row.split(',').map(str::trim).collect();
            if cells.len() != header.len() {
                return Err(read_error(
                    file,
                    Some(line),
                    format!("{} fields, the header has {}", cells.len(), header.len()),
                ));
            }
            let number = |c: usize| -> Result<f64, BuildError> {
                match cells[c].parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(read_error(
                        file,
                        Some(line),
                        format!(
                            "column `{}`: `{}` is not a finite number",
                            header[c], cells[c]
                        ),
                    )),
                }
            };
            let t = number(t_col)?;
            if let Some(&prev) = times.last() {
                if t <= prev {
                    return Err(read_error(
                        file,
                        Some(line),
                        format!(
                            "time {t} is not after the previous time {prev} (line {last_line}): the time column `{time}` must be strictly increasing"
                        ),
                    ));
                }
            }
            times.push(t);
            for (k, &c) in wanted.iter().enumerate() {
                values[k].push(number(c)?);
            }
            last_line = line;
        }
        if times.is_empty() {
            return Err(read_error(
                file,
                None,
                "no data rows after the header".into(),
            ));
        }
        Ok(FromFile {
            names: wanted.iter().map(|&c| header[c].to_string()).collect(),
            times,
            values,
            interpolation,
            extrapolation,
            segment: 0,
        })
    }

    fn value(&self, c: usize, t: f64) -> f64 {
        let (ts, vs) = (&self.times, &self.values[c]);
        let n = ts.len();
        let k = self.segment;
        let line = |i: usize, t: f64| {
            if n == 1 {
                vs[0]
            } else {
                vs[i] + (vs[i + 1] - vs[i]) * (t - ts[i]) / (ts[i + 1] - ts[i])
            }
        };
        if k == 0 {
            return match self.extrapolation {
                DataExtrapolation::Hold => vs[0],
                DataExtrapolation::Zero => 0.0,
                DataExtrapolation::Linear if self.interpolation == DataInterpolation::Linear => {
                    line(0, t)
                }
                DataExtrapolation::Linear => vs[0],
            };
        }
        if k == n {
            return match self.extrapolation {
                DataExtrapolation::Hold => vs[n - 1],
                DataExtrapolation::Zero => 0.0,
                DataExtrapolation::Linear if self.interpolation == DataInterpolation::Linear => {
                    line(n.saturating_sub(2), t)
                }
                DataExtrapolation::Linear => vs[n - 1],
            };
        }
        match self.interpolation {
            DataInterpolation::Zoh => vs[k - 1],
            DataInterpolation::Linear => line(k - 1, t),
        }
    }
}

fn build_from_file(args: &mut BlockArgs) -> Result<Box<dyn Block>, BuildError> {
    let name = args
        .text("file")?
        .ok_or_else(|| BuildError::param("file", "missing required parameter `file`"))?;
    let interpolation = match args.text("interpolation")?.unwrap_or("linear") {
        "linear" => DataInterpolation::Linear,
        "zoh" => DataInterpolation::Zoh,
        other => {
            return Err(BuildError::param(
                "interpolation",
                format!("`interpolation` must be \"linear\" or \"zoh\", got \"{other}\""),
            ))
        }
    };
    let extrapolation = match args.text("extrapolation")?.unwrap_or("hold") {
        "hold" => DataExtrapolation::Hold,
        "zero" => DataExtrapolation::Zero,
        "linear" => DataExtrapolation::Linear,
        other => {
            return Err(BuildError::param(
                "extrapolation",
                format!(
                    "`extrapolation` must be \"hold\", \"zero\" or \"linear\", got \"{other}\""
                ),
            ))
        }
    };
    let path: PathBuf = match args.dir() {
        Some(dir) => dir.join(name),
        None => PathBuf::from(name),
    };
    let text = std::fs::read_to_string(&path)
        .map_err(|e| BuildError::param("file", format!("cannot read {}: {e}", path.display())))?;
    Ok(Box::new(FromFile::parse(
        &path,
        &text,
        args.text("time")?.unwrap_or("t"),
        args.text("columns")?,
        interpolation,
        extrapolation,
    )?))
}

impl Block for FromFile {
    fn ports(&self) -> Ports {
        ports_owned(Vec::new(), self.names.clone())
    }
    fn output(&self, t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        for (c, slot) in y.iter_mut().enumerate() {
            *slot = self.value(c, t);
        }
    }
    // The segment is a function of time alone: it changes only at the data times, which are
    // the block's breakpoints, decided from the time queued (never the landing's own time).
    fn take_breakpoint(&mut self, at: f64) -> bool {
        let segment = self.times.partition_point(|&d| d <= at);
        let changed = segment != self.segment;
        self.segment = segment;
        changed
    }
    fn next_breakpoint(&self, after: f64) -> Option<f64> {
        self.times
            .get(self.times.partition_point(|&d| d <= after))
            .copied()
    }
    fn linear_model(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<LinearModel> {
        Some(static_model(Vec::new(), None))
    }
}
