//! Time and peak memory of reading and writing one learner checkpoint, streamed
//! (`read_file`/`write_file`) or through one in-memory buffer (`decode`/`encode`, how
//! files were read and written before streaming). One JSON line; peak memory from
//! `/usr/bin/time -f %M`, one process per mode:
//!
//! ```sh
//! for m in buffered streamed; do /usr/bin/time -f "maxrss_kb %M" \
//!   target/release/examples/checkpoint_io $m <run>/checkpoints/learner-000500.ckpt; done
//! ```

use anyhow::{Context, Result};
use darl_learner::checkpoint::LearnerCheckpoint;
use darl_protocol::codec::{FileKind, decode, encode, read_file, write_file};
use std::path::{Path, PathBuf};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let [_, mode, src] = &args[..] else {
        anyhow::bail!("usage: checkpoint_io buffered|streamed <learner checkpoint>");
    };
    let src = Path::new(src);
    let dst = PathBuf::from(format!("{}.copy", src.display()));
    let t = std::time::Instant::now();
    let c: LearnerCheckpoint = match mode.as_str() {
        "buffered" => decode(src, FileKind::Checkpoint, &std::fs::read(src)?)?,
        "streamed" => read_file(src, FileKind::Checkpoint)?,
        m => anyhow::bail!("mode {m}: buffered or streamed"),
    };
    let read_s = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    if mode == "buffered" {
        let bytes = encode(FileKind::Checkpoint, &c).map_err(anyhow::Error::msg)?;
        std::fs::write(&dst, bytes)?;
    } else {
        write_file(&dst, FileKind::Checkpoint, &c)?;
    }
    let write_s = t.elapsed().as_secs_f64();
    let same = same_bytes(src, &dst)?;
    std::fs::remove_file(&dst).with_context(|| format!("removing {}", dst.display()))?;
    println!(
        "{{\"mode\":\"{mode}\",\"bytes\":{},\"read_s\":{read_s:.3},\"write_s\":{write_s:.3},\"same_bytes\":{same}}}",
        std::fs::metadata(src)?.len()
    );
    Ok(())
}

/// Whether two files hold the same bytes, compared a block at a time (reading both
/// whole would be the largest allocation of the run).
fn same_bytes(a: &Path, b: &Path) -> Result<bool> {
    use std::io::Read;
    let (mut fa, mut fb) = (std::fs::File::open(a)?, std::fs::File::open(b)?);
    let (mut ba, mut bb) = (vec![0u8; 1 << 20], vec![0u8; 1 << 20]);
    loop {
        let n = fa.read(&mut ba)?;
        let mut m = 0;
        while m < n {
            let k = fb.read(&mut bb[m..n])?;
            if k == 0 {
                return Ok(false);
            }
            m += k;
        }
        if n == 0 {
            return Ok(fb.read(&mut bb[..1])? == 0);
        }
        if ba[..n] != bb[..n] {
            return Ok(false);
        }
    }
}
