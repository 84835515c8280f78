//! The one metrics schema of every training run (`adversar train`, `adversar shared train`):
//! CleanRL's `global_step`, `name`, `value`, one per line as JSON or as a CSV row, with CleanRL's
//! names (`charts/episodic_return`, `losses/qf_loss`, ...; the adversary's losses as `losses/adv_*`,
//! the validation set's figures as `eval/*`).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use adversar::sac::Losses;
use adversar::train::Episode;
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

    /// An episode's figures at `step`: its returns, its length and its flow time when it found
    /// every target.
    pub fn episode(&mut self, step: u64, episode: &Episode) -> Result<()> {
        self.write(step, "charts/episodic_return", f64::from(episode.coop_return))?;
        self.write(step, "charts/adversary_return", f64::from(episode.adv_return))?;
        self.write(step, "charts/episodic_length", f64::from(episode.length))?;
        if let Some(f) = episode.flow_time {
            self.write(step, "charts/flow_time", f64::from(f))?;
        }
        Ok(())
    }

    /// An update's losses at `step`: the team's under their names, the adversary's as `losses/adv_*`.
    pub fn losses(&mut self, step: u64, coop: &Losses, adversary: Option<&Losses>) -> Result<()> {
        for (name, v) in coop.metrics() {
            self.write(step, name, v)?;
        }
        for (name, v) in adversary.map(Losses::metrics).into_iter().flatten() {
            self.write(step, &name.replace("losses/", "losses/adv_"), v)?;
        }
        Ok(())
    }

    pub fn flush(&mut self) -> Result<()> {
        self.out.flush()?;
        Ok(())
    }
}
