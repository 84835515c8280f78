//! The machine a reproduction ran on, as `results.json` records it beside the training time.

/// Cores, CPU model and operating system.
#[derive(Debug, Clone)]
pub struct Machine {
    /// Logical cores (`std::thread::available_parallelism`).
    pub cores: usize,
    /// The CPU model, from `/proc/cpuinfo` where readable.
    pub cpu: Option<String>,
    /// The operating system and architecture.
    pub os: String,
}

impl Machine {
    /// This machine.
    pub fn probe() -> Self {
        Self {
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            cpu: cpu_model(),
            os: format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
        }
    }
}

/// The CPU model named in `/proc/cpuinfo`, where there is one.
fn cpu_model() -> Option<String> {
    let text = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    text.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split_once(':')).map(|(_, v)| v.trim().to_owned())
}
