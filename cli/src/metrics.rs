//! The one metrics schema of every training run (`adversar train`, `adversar shared train`):
//! CleanRL's `global_step`, `name`, `value`, one per line as JSON or as a CSV row, with CleanRL's
//! names (`charts/episodic_return`, `losses/qf_loss`, ...; the adversary's losses as `losses/adv_*`,
//! the validation set's figures as `eval/*`).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use anyhow::{Context, Result};

/// How metrics are written.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum MetricsFormat {
    /// One JSON object per line.
    Jsonl,
    /// `global_step,name,value` rows.
    Csv,
}

/// A metrics file: one JSON object or CSV row per value, appended to when `append` (a resumed run).
pub struct Metrics {
    out: BufWriter<File>,
    format: MetricsFormat,
}

impl Metrics {
    pub fn open(path: &Path, format: MetricsFormat, append: bool) -> Result<Self> {
        let exists = path.exists();
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(append)
            .write(true)
            .truncate(!append)
            .open(path)
            .with_context(|| format!("cannot open {}", path.display()))?;
        let mut out = BufWriter::new(file);
        if matches!(format, MetricsFormat::Csv) && !(append && exists) {
            writeln!(out, "global_step,name,value")?;
        }
        Ok(Self { out, format })
    }

    pub fn write(&mut self, step: u64, name: &str, value: f64) -> Result<()> {
        match self.format {
            MetricsFormat::Jsonl => {
                writeln!(self.out, "{}", serde_json::json!({"global_step": step, "name": name, "value": value}))?
            }
            MetricsFormat::Csv => writeln!(self.out, "{step},{name},{value}")?,
        }
        Ok(())
    }

    pub fn flush(&mut self) -> Result<()> {
        self.out.flush()?;
        Ok(())
    }
}
