//! caustic-compare: one layer of a rendered EXR against a reference (see the library's docs).

use std::path::PathBuf;

use caustic_compare::diff;
use caustic_compare::files::{MaskChoice, Reference, Request, compare_files};
use clap::{Parser, ValueEnum};

#[derive(Clone, Copy, Debug, ValueEnum)]
enum MaskArg {
    /// Pixels whose samples all first hit a caustic receiver (the render's receiver.Y, and the
    /// reference's when it has one).
    Receiver,
    /// Every pixel (the closed form keeps only its own region).
    All,
}

/// Compares one layer of a rendered EXR (default: caustic) with a reference EXR or with the
/// closed form of the mirror scenes, and prints one line:
/// rel_rmse = sqrt(mean((L - L_ref)^2)) / mean(L_ref), bias = mean(L - L_ref) / mean(L_ref),
/// the per-pixel relative RMS (over pixels where L_ref >= 1% of its mean), the largest error
/// and its pixel, and the count of non-finite pixels. A pixel's value L is the mean of its R,
/// G and B.
#[derive(Parser, Debug)]
#[command(version, about, long_about)]
struct Cli {
    /// The rendered EXR.
    render: PathBuf,

    /// The reference EXR (same size, same layer).
    #[arg(
        long,
        required_unless_present = "closed_form",
        conflicts_with = "closed_form"
    )]
    reference: Option<PathBuf>,

    /// Compare with the closed form of this mirror scene (mirror.gltf, mirror-schlick.gltf):
    /// over the floor pixels --margin-px pixels and --margin-m metres inside the caustic.
    #[arg(long)]
    closed_form: Option<PathBuf>,

    /// The layer: caustic, direct, specular, beauty, or any `NAME` with NAME.R/G/B or NAME.Y.
    #[arg(long, default_value = "caustic")]
    layer: String,

    #[arg(long, value_enum, default_value_t = MaskArg::Receiver)]
    mask: MaskArg,

    /// The closed form's camera (index in the scene).
    #[arg(long, default_value_t = 0)]
    camera: usize,

    #[arg(long, default_value_t = 3)]
    margin_px: u32,

    #[arg(long, default_value_t = 0.1)]
    margin_m: f32,

    /// Write the figures as JSON.
    #[arg(long)]
    json: Option<PathBuf>,

    /// Write the signed error L - L_ref as a false-colour PNG (red: render brighter, blue:
    /// darker, grey: outside the mask).
    #[arg(long)]
    diff: Option<PathBuf>,

    /// Also compare the energy within this many pixels of the reference's brightest pixel
    /// (a focus, such as the glass sphere's): `focus_energy_ratio` = render / reference.
    #[arg(long)]
    focus_px: Option<f64>,

    /// |error| at which the diff's colours saturate (default: its 99th percentile).
    #[arg(long)]
    diff_scale: Option<f64>,
}

fn main() -> std::process::ExitCode {
    tool_support::finish("caustic-compare", real_main())
}

fn real_main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let reference = match (cli.reference, cli.closed_form) {
        (Some(r), _) => Reference::Exr(r),
        (None, Some(scene)) => Reference::ClosedForm {
            scene,
            camera: cli.camera,
            margin_px: cli.margin_px,
            margin_m: cli.margin_m,
        },
        (None, None) => anyhow::bail!("give --reference or --closed-form"),
    };
    let mut req = Request::new(cli.render, reference);
    req.layer = cli.layer;
    req.mask = match cli.mask {
        MaskArg::Receiver => MaskChoice::Receiver,
        MaskArg::All => MaskChoice::All,
    };
    let (mut report, prepared) = compare_files(&req)?;
    if let Some(r) = cli.focus_px {
        if !(r.is_finite() && r >= 0.0) {
            anyhow::bail!("--focus-px must be a number of pixels, not {r}");
        }
        report.focus = prepared.focus(r);
    }
    println!("{}", report.line());
    if let Some(f) = &report.focus {
        println!(
            "focus at pixel ({}, {}): energy within {} px {:.6e} against the reference's {:.6e}: ratio {:.4}",
            f.pixel[0], f.pixel[1], f.radius, f.render, f.reference, f.ratio
        );
    }
    if let Some(path) = &cli.json {
        let mut text = serde_json::to_string_pretty(&report)?;
        text.push('\n');
        caustic_compare::write_atomically(path, text.as_bytes())?;
    }
    if let Some(path) = &cli.diff {
        let error = prepared.error();
        let scale = match cli.diff_scale {
            Some(s) if s.is_finite() && s > 0.0 => s,
            Some(s) => anyhow::bail!("--diff-scale must be a positive number, not {s}"),
            None => diff::default_scale(&error, &prepared.mask),
        };
        diff::write_png(
            path,
            prepared.width,
            prepared.height,
            &error,
            &prepared.mask,
            scale,
        )?;
        eprintln!(
            "diff {}: colours saturate at |error| = {scale:.4e}",
            path.display()
        );
    }
    Ok(())
}
