//! `.npz` export (a zip of `.npy` arrays) so that Python users can `np.load` demos.

use anyhow::{Context, Result};
use darl_learner::expert::Demos;
use std::io::Write;
use std::path::Path;

/// One array: its `.npy` dtype, shape and little-endian bytes.
struct Array {
    name: &'static str,
    descr: &'static str,
    shape: Vec<usize>,
    bytes: Vec<u8>,
}

fn f32s(name: &'static str, v: &[f32], shape: Vec<usize>) -> Array {
    Array {
        name,
        descr: "<f4",
        shape,
        bytes: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
    }
}

fn f64s(name: &'static str, v: &[f64]) -> Array {
    Array {
        name,
        descr: "<f8",
        shape: vec![v.len()],
        bytes: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
    }
}

fn bools(name: &'static str, v: &[bool]) -> Array {
    Array {
        name,
        descr: "|b1",
        shape: vec![v.len()],
        bytes: v.iter().map(|&b| b as u8).collect(),
    }
}

/// The `.npy` v1.0 encoding: magic, header dict padded to 64 bytes, raw data.
fn npy(a: &Array) -> Vec<u8> {
    let shape = match a.shape.as_slice() {
        [n] => format!("({n},)"),
        dims => format!(
            "({})",
            dims.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut header = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': {shape}, }}",
        a.descr
    );
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(&a.bytes);
    out
}

/// Writes `obs, acts, next_obs, rews, terminated, truncated` (plus episode returns and
/// lengths) as an uncompressed `.npz`.
pub fn write_demos(path: &Path, d: &Demos) -> Result<()> {
    let n = d.len();
    let lengths: Vec<f64> = d.episode_lengths.iter().map(|&l| l as f64).collect();
    let arrays = [
        f32s("obs", &d.obs, vec![n, d.obs_dim]),
        f32s("acts", &d.acts, vec![n, d.act_dim]),
        f32s("next_obs", &d.next_obs, vec![n, d.obs_dim]),
        f32s("rews", &d.rews, vec![n]),
        bools("terminated", &d.terminated),
        bools("truncated", &d.truncated),
        f64s("episode_returns", &d.episode_returns),
        f64s("episode_lengths", &lengths),
    ];
    let file =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for a in &arrays {
        zip.start_file(format!("{}.npy", a.name), opts)?;
        zip.write_all(&npy(a))?;
    }
    zip.finish()
        .with_context(|| format!("finishing {}", path.display()))?;
    Ok(())
}
