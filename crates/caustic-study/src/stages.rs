//! The pipeline's stages run as subprocesses (the study times what a user runs), each with
//! `--stats FILE.json`, whose figures are the only times the study reports.
//!
//! Keys read from the stages' `--stats` JSON:
//! - photon-trace: `seconds`, `photons_emitted`, `photons_stored`;
//! - photon-balance: `seconds`, `photons`;
//! - caustic-render: `seconds_load_scene`, every `maps[i].seconds_load` (`seconds_load_map`
//!   in reports without `maps`), `nearest`, `max_radius`, `filter`, `spp`, and per view `views[i].camera`, `views[i].seconds_render`,
//!   `views[i].output`.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use serde_json::Value;

/// Where the stage binaries are and how many threads they get.
#[derive(Clone, Debug)]
pub struct Stages {
    pub bin_dir: PathBuf,
    pub threads: usize,
}

/// photon-trace's figures.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    pub seconds: f64,
    pub photons_emitted: u64,
    pub photons_stored: u64,
}

/// photon-balance's figures.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Balance {
    pub seconds: f64,
    pub photons: u64,
}

/// One view of a caustic-render run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct View {
    pub camera: String,
    pub seconds_render: f64,
    pub output: PathBuf,
}

/// caustic-render's figures.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Render {
    /// Scene (with its BVH) and map loading, once for all views.
    pub seconds_load: f64,
    pub nearest: u64,
    pub max_radius: f64,
    pub filter: String,
    pub spp: u64,
    pub views: Vec<View>,
}

fn key<'a>(v: &'a Value, k: &str, what: &str) -> Result<&'a Value> {
    v.get(k)
        .with_context(|| format!("{what} --stats: no key `{k}`"))
}

fn f64_key(v: &Value, k: &str, what: &str) -> Result<f64> {
    key(v, k, what)?
        .as_f64()
        .with_context(|| format!("{what} --stats: `{k}` is not a number"))
}

fn u64_key(v: &Value, k: &str, what: &str) -> Result<u64> {
    key(v, k, what)?
        .as_u64()
        .with_context(|| format!("{what} --stats: `{k}` is not a count"))
}

fn read_json(path: &Path, what: &str) -> Result<Value> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{what}: no --stats file {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{what}: {} is not JSON", path.display()))
}

impl Stages {
    /// The binaries beside this program (scripts build them into one target directory).
    pub fn beside_this_program(threads: usize) -> Result<Stages> {
        let exe = std::env::current_exe().context("locating this program")?;
        let bin_dir = exe
            .parent()
            .context("this program has no directory")?
            .to_path_buf();
        let s = Stages { bin_dir, threads };
        for name in ["photon-trace", "photon-balance", "caustic-render"] {
            let p = s.bin(name);
            if !p.exists() {
                bail!(
                    "{} is missing: build the workspace's binaries (cargo build --release)",
                    p.display()
                );
            }
        }
        Ok(s)
    }

    pub fn bin(&self, name: &str) -> PathBuf {
        self.bin_dir
            .join(format!("{name}{}", std::env::consts::EXE_SUFFIX))
    }

    /// Runs a stage; its stderr is kept and its last line reported on failure.
    fn run(&self, name: &str, args: Vec<OsString>) -> Result<()> {
        let mut cmd = Command::new(self.bin(name));
        cmd.args(&args)
            .env("RAYON_NUM_THREADS", self.threads.to_string());
        let out = cmd
            .output()
            .with_context(|| format!("running {}", self.bin(name).display()))?;
        if !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            let last = err
                .trim()
                .lines()
                .last()
                .unwrap_or("(no message)")
                .to_string();
            let shown: Vec<String> = args
                .iter()
                .map(|a| a.to_string_lossy().into_owned())
                .collect();
            bail!("{name} {} failed: {last}", shown.join(" "));
        }
        Ok(())
    }

    pub fn trace(
        &self,
        scene: &Path,
        photons: u64,
        seed: u64,
        flags: &[String],
        stream: &Path,
        stats: &Path,
    ) -> Result<Trace> {
        let mut args: Vec<OsString> = vec![
            scene.into(),
            "--photons".into(),
            photons.to_string().into(),
            "--seed".into(),
            seed.to_string().into(),
            "-o".into(),
            stream.into(),
            "--stats".into(),
            stats.into(),
        ];
        args.extend(flags.iter().map(OsString::from));
        self.run("photon-trace", args)?;
        let v = read_json(stats, "photon-trace")?;
        Ok(Trace {
            seconds: f64_key(&v, "seconds", "photon-trace")?,
            photons_emitted: u64_key(&v, "photons_emitted", "photon-trace")?,
            photons_stored: u64_key(&v, "photons_stored", "photon-trace")?,
        })
    }

    pub fn balance(
        &self,
        streams: &[PathBuf],
        map: &Path,
        unbalanced: bool,
        stats: &Path,
    ) -> Result<Balance> {
        let mut args: Vec<OsString> = streams.iter().map(|s| s.into()).collect();
        args.extend(["-o".into(), map.into(), "--stats".into(), stats.into()]);
        if unbalanced {
            args.push("--unbalanced".into());
        }
        self.run("photon-balance", args)?;
        let v = read_json(stats, "photon-balance")?;
        Ok(Balance {
            seconds: f64_key(&v, "seconds", "photon-balance")?,
            photons: u64_key(&v, "photons", "photon-balance")?,
        })
    }

    /// Traces `photons` of `scene` and balances them into `map` (the default layout), in the
    /// work directory `work` (the stream and the two stats files; the stream is removed).
    pub fn trace_to_map(
        &self,
        scene: &Path,
        photons: u64,
        seed: u64,
        flags: &[String],
        work: &Path,
        map: &Path,
    ) -> Result<(Trace, Balance)> {
        let stream = work.join("trace.pms");
        let t = self.trace(scene, photons, seed, flags, &stream, &work.join("t.json"))?;
        let b = self.balance(
            std::slice::from_ref(&stream),
            map,
            false,
            &work.join("b.json"),
        )?;
        std::fs::remove_file(&stream).ok();
        Ok((t, b))
    }

    /// Renders `scene` with `map`; `args` are passed to caustic-render as they are (the
    /// estimator setting, `--camera`, `--resolution`, ...).
    pub fn render(
        &self,
        scene: &Path,
        map: &Path,
        args: &[String],
        output: &str,
        stats: &Path,
    ) -> Result<Render> {
        let mut a: Vec<OsString> = vec![scene.into(), "--map".into(), map.into()];
        a.extend(args.iter().map(OsString::from));
        a.extend(["-o".into(), output.into(), "--stats".into(), stats.into()]);
        self.run("caustic-render", a)?;
        let w = "caustic-render";
        let v = read_json(stats, w)?;
        let views = key(&v, "views", w)?
            .as_array()
            .with_context(|| format!("{w} --stats: `views` is not a list"))?
            .iter()
            .map(|view| {
                Ok(View {
                    camera: key(view, "camera", w)?
                        .as_str()
                        .unwrap_or_default()
                        .to_string(),
                    seconds_render: f64_key(view, "seconds_render", w)?,
                    output: PathBuf::from(key(view, "output", w)?.as_str().unwrap_or_default()),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        // Every map's loading (a progressive run loads several); older reports name one.
        let maps_load = match v.get("maps").and_then(Value::as_array) {
            Some(maps) if !maps.is_empty() => maps
                .iter()
                .map(|m| f64_key(m, "seconds_load", w))
                .sum::<Result<f64>>()?,
            _ => f64_key(&v, "seconds_load_map", w)?,
        };
        Ok(Render {
            seconds_load: f64_key(&v, "seconds_load_scene", w)? + maps_load,
            nearest: u64_key(&v, "nearest", w)?,
            max_radius: f64_key(&v, "max_radius", w)?,
            filter: key(&v, "filter", w)?
                .as_str()
                .unwrap_or_default()
                .to_string(),
            spp: u64_key(&v, "spp", w)?,
            views,
        })
    }
}

/// `1e6`, `3e7`, `200000`: a count written either way.
pub fn parse_count(s: &str) -> Result<u64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if !((1.0..=1e12).contains(&v) && v.fract() == 0.0) {
        return Err(format!("{s:?} is not a count from 1 to 1e12"));
    }
    Ok(v as u64)
}

/// A count as the study prints it: 1e4, 3e7, 250000.
pub fn show_count(n: u64) -> String {
    let e = (n as f64).log10().floor() as i32;
    let m = n as f64 / 10f64.powi(e);
    if e >= 4 && (m - m.round()).abs() < 1e-9 {
        format!("{}e{e}", m.round())
    } else {
        n.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts() {
        assert_eq!(parse_count("1e6"), Ok(1_000_000));
        assert_eq!(parse_count("30000"), Ok(30_000));
        assert!(parse_count("1.5").is_err() && parse_count("x").is_err());
        assert_eq!(show_count(30_000_000), "3e7");
        assert_eq!(show_count(10_000), "1e4");
        assert_eq!(show_count(250_000), "250000");
        assert_eq!(show_count(500), "500");
    }
}
