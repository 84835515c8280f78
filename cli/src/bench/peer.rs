//! Peer implementations timed in the same run as ours: a command that prints one JSON report
//! (`../shared/peers/torch-sac-peer.sh`'s format for `bench sac`, one named rate for `bench env`
//! and `bench train`), run between our own measurements so that both see the same machine, and
//! the ratio of the two.

use std::process::Command;

use anyhow::{Context, Result, bail};
use serde::Deserialize;

/// Milliseconds per update over a peer's repetitions.
#[derive(Debug, Clone, Copy, Deserialize)]
pub struct PeerStat {
    /// Median.
    pub median: f64,
}

/// One thread count's figures in a peer's report.
#[derive(Debug, Clone, Deserialize)]
pub struct PeerRow {
    /// Threads the peer ran on.
    pub threads: usize,
    /// The full update (both teams).
    pub full_ms: PeerStat,
}

/// What a peer command prints: `{"variant": ..., "torch": ..., "results": [{"threads", "full_ms": {"median", ...}}]}`.
#[derive(Debug, Clone, Deserialize)]
pub struct PeerReport {
    /// Which variant of the peer ran (for the table).
    #[serde(default)]
    pub variant: Option<String>,
    /// The peer's framework version (for the table).
    #[serde(default)]
    pub torch: Option<String>,
    /// One row per thread count.
    pub results: Vec<PeerRow>,
}

impl PeerReport {
    /// The peer's median full update at `threads`, if it measured that count.
    pub fn full_ms(&self, threads: usize) -> Option<f64> {
        self.results.iter().find(|r| r.threads == threads).map(|r| r.full_ms.median)
    }

    /// A short name: the variant and the framework version when the peer gives them.
    pub fn label(&self, command: &str) -> String {
        match (&self.variant, &self.torch) {
            (Some(v), Some(t)) => format!("{v} (torch {t})"),
            (Some(v), None) => v.clone(),
            _ => command.to_owned(),
        }
    }
}

/// Runs `command` through `sh -c` with ` --threads <list>` appended and parses the last JSON line
/// it prints. A peer that fails, prints no JSON or leaves out a thread count is an error that
/// names the command.
pub fn run(command: &str, threads: &[usize]) -> Result<PeerReport> {
    let list = threads.iter().map(ToString::to_string).collect::<Vec<_>>().join(",");
    let line = format!("{command} --threads {list}");
    let json = last_json_line(&line, r#"{"results": [{"threads", "full_ms": {"median"}}]}"#)?;
    let report: PeerReport = serde_json::from_str(&json).with_context(|| {
        format!("--peer: `{line}` printed JSON without `results[].threads` and `results[].full_ms.median`")
    })?;
    for &t in threads {
        if report.full_ms(t).is_none() {
            bail!("--peer: `{line}` reported no figure for {t} thread(s)");
        }
    }
    Ok(report)
}

/// Runs `command` through `sh -c` as it is and reads the positive number `field` of the last JSON
/// line it prints (for `bench env`, `{"steps_per_s": ...}`).
pub fn rate(command: &str, field: &str) -> Result<f64> {
    let json = last_json_line(command, &format!(r#"{{"{field}": <number>}}"#))?;
    let value: serde_json::Value =
        serde_json::from_str(&json).with_context(|| format!("--peer: `{command}` printed a line that is not JSON"))?;
    match value.get(field).and_then(serde_json::Value::as_f64) {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => bail!("--peer: `{command}` printed JSON without a positive number `{field}`: {json}"),
    }
}

/// The last line of standard output of `sh -c line` that starts with `{`; `expected` describes
/// the JSON for the error when there is none.
fn last_json_line(line: &str, expected: &str) -> Result<String> {
    let out =
        Command::new("sh").arg("-c").arg(line).output().with_context(|| format!("--peer: cannot run `{line}`"))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = err.lines().rev().take(5).collect();
        bail!("--peer: `{line}` failed ({}):\n{}", out.status, tail.into_iter().rev().collect::<Vec<_>>().join("\n"));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let json = text.lines().rev().find(|l| l.trim_start().starts_with('{'));
    json.map(str::to_owned).with_context(|| format!("--peer: `{line}` printed no JSON line (expected {expected})"))
}

/// Median, minimum and maximum of a non-empty list.
pub fn spread(values: &[f64]) -> (f64, f64, f64) {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0], v[v.len() - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_peer_report_is_read_and_checked_for_every_thread_count() {
        let cmd = r#"f() { echo '{"variant":"eager","torch":"2.15","results":[{"threads":1,"full_ms":{"median":51.0}},{"threads":2,"full_ms":{"median":30.5}}]}'; }; f"#;
        let report = run(cmd, &[1, 2]).unwrap();
        assert_eq!(report.full_ms(1), Some(51.0));
        assert_eq!(report.full_ms(2), Some(30.5));
        assert_eq!(report.label(cmd), "eager (torch 2.15)");
        let err = run(cmd, &[1, 4]).unwrap_err().to_string();
        assert!(err.contains("no figure for 4 thread(s)"), "{err}");
    }

    #[test]
    fn a_failing_or_silent_peer_is_an_error_that_names_it() {
        let err = format!("{:#}", run("echo oops >&2; false", &[1]).unwrap_err());
        assert!(err.contains("failed") && err.contains("oops"), "{err}");
        let err = format!("{:#}", run("echo not json", &[1]).unwrap_err());
        assert!(err.contains("printed no JSON line"), "{err}");
    }

    #[test]
    fn a_peer_rate_is_the_named_positive_number() {
        assert_eq!(rate(r#"echo progress; echo '{"steps_per_s": 1455.5}'"#, "steps_per_s").unwrap(), 1455.5);
        for bad in [r#"echo '{"steps": 3}'"#, r#"echo '{"steps_per_s": -1}'"#, r#"echo '{"steps_per_s": "fast"}'"#] {
            let err = format!("{:#}", rate(bad, "steps_per_s").unwrap_err());
            assert!(err.contains("without a positive number `steps_per_s`"), "{bad}: {err}");
        }
    }

    #[test]
    fn spread_gives_median_min_max() {
        assert_eq!(spread(&[3.0, 1.0, 2.0]), (2.0, 1.0, 3.0));
    }
}
