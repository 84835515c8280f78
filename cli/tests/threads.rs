//! One seed gives one run whatever the thread count: training with `RAYON_NUM_THREADS=1` and `=2`
//! leaves the same weights, critics and optimiser states included (ARCHITECTURE.md invariant).

use std::path::{Path, PathBuf};
use std::process::Command;

fn train(threads: &str, out: &Path) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let run = Command::new(env!("CARGO_BIN_EXE_adversar"))
        .current_dir(&root)
        .env("RAYON_NUM_THREADS", threads)
        .env_remove("CANDLE_NUM_THREADS")
        .args(["train", "--scenario", "maps/training_room.txt", "--case", "iv", "--preset", "quick"])
        .args(["--steps", "1200", "--seed", "3", "--quiet", "--out"])
        .arg(out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "training with {threads} thread(s) failed: {stderr}");
}

/// Every tensor of a safetensors file, by name, as raw bytes.
fn tensors(path: &Path) -> Vec<(String, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let mut out: Vec<_> = st.tensors().into_iter().map(|(name, view)| (name, view.data().to_vec())).collect();
    out.sort();
    out
}

#[test]
fn one_and_two_threads_train_bit_identical_weights() {
    let dir = std::env::temp_dir().join(format!("adversar-threads-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (one, two) = (dir.join("one"), dir.join("two"));
    train("1", &one);
    train("2", &two);
    for file in ["policy.safetensors", "checkpoint/coop.safetensors", "checkpoint/adversary.safetensors"] {
        let (a, b) = (tensors(&one.join(file)), tensors(&two.join(file)));
        assert!(!a.is_empty(), "{file} holds no tensors");
        assert_eq!(a.len(), b.len(), "{file}: tensor count");
        for ((name, x), (name_b, y)) in a.iter().zip(&b) {
            assert_eq!(name, name_b, "{file}");
            assert!(x == y, "{file}: tensor {name} differs between 1 and 2 threads");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
