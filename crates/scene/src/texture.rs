//! Base-colour textures: an image decoded from sRGB, a glTF sampler's wrap modes and filter,
//! and the lookup at a texture coordinate.
//!
//! Only the RGB channels are used; the alpha channel (glTF's alpha coverage or blending) is
//! ignored, as the renderer has no cut-outs or blending. No mip maps: minification is sampled
//! with the magnification filter (bilinear unless the sampler asks for nearest).

use std::sync::Arc;

use glam::{Vec2, Vec3};

/// How coordinates outside [0, 1] map onto the image (glTF sampler `wrapS` / `wrapT`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Wrap {
    #[default]
    Repeat,
    ClampToEdge,
    MirroredRepeat,
}

impl Wrap {
    /// The texel index in [0, n) for a (possibly out-of-range) integer index `i`.
    #[inline]
    fn index(self, i: i64, n: u32) -> usize {
        let n = n as i64;
        let j = match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::ClampToEdge => i.clamp(0, n - 1),
            Wrap::MirroredRepeat => {
                let m = i.rem_euclid(2 * n);
                if m < n { m } else { 2 * n - 1 - m }
            }
        };
        j as usize
    }
}

/// Texel filter (glTF sampler `magFilter`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Filter {
    Nearest,
    #[default]
    Bilinear,
}

/// A glTF sampler as far as the renderer uses it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Sampler {
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
    pub filter: Filter,
}

/// Texel storage: 8-bit images stay sRGB-encoded (3 bytes a texel, decoded through a table),
/// deeper ones are decoded to linear f32 once.
#[derive(Clone, Debug)]
enum Texels {
    Srgb8(Vec<[u8; 3]>),
    Linear(Vec<Vec3>),
}

/// A decoded image, rows from the top (glTF's v = 0 is the image's first row).
#[derive(Clone, Debug)]
pub struct Image {
    width: u32,
    height: u32,
    texels: Texels,
}

/// The sRGB transfer function, decoded to linear (IEC 61966-2-1).
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The 256 linear values of 8-bit sRGB codes.
fn srgb8_table() -> &'static [f32; 256] {
    static TABLE: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|i| srgb_to_linear(i as f32 / 255.0)))
}

impl Image {
    /// From 8-bit sRGB RGB texels, row by row from the top. `None` when the sizes disagree or
    /// the image is empty.
    pub fn from_srgb8(width: u32, height: u32, texels: Vec<[u8; 3]>) -> Option<Image> {
        (width > 0 && height > 0 && texels.len() == width as usize * height as usize).then_some(
            Image {
                width,
                height,
                texels: Texels::Srgb8(texels),
            },
        )
    }

    /// From linear RGB texels (already decoded), row by row from the top.
    pub fn from_linear(width: u32, height: u32, texels: Vec<Vec3>) -> Option<Image> {
        let ok = width > 0
            && height > 0
            && texels.len() == width as usize * height as usize
            && texels.iter().all(|t| t.is_finite());
        ok.then_some(Image {
            width,
            height,
            texels: Texels::Linear(texels),
        })
    }

    /// From the gltf crate's decoded image (grey, grey-alpha, RGB or RGBA; 8 or 16 bits, or
    /// float), treating integer data as sRGB-encoded (glTF: base colour textures are sRGB) and
    /// float data as linear, clamped to [0, 1]. Alpha is dropped.
    pub fn from_gltf(data: &gltf::image::Data) -> Result<Image, String> {
        use gltf::image::Format::*;
        let (w, h) = (data.width, data.height);
        let n = w as usize * h as usize;
        let (channels, bytes) = match data.format {
            R8 => (1, 1),
            R8G8 => (2, 1),
            R8G8B8 => (3, 1),
            R8G8B8A8 => (4, 1),
            R16 => (1, 2),
            R16G16 => (2, 2),
            R16G16B16 => (3, 2),
            R16G16B16A16 => (4, 2),
            R32G32B32FLOAT => (3, 4),
            R32G32B32A32FLOAT => (4, 4),
        };
        if n == 0 || data.pixels.len() != n * channels * bytes {
            return Err(format!("decoded to {w}x{h} pixels of the wrong size"));
        }
        // Grey (with or without alpha) is the same value in all three channels.
        let rgb = |texel: &[u8], value: &dyn Fn(&[u8]) -> f32| -> [f32; 3] {
            let c = |k: usize| value(&texel[k * bytes..(k + 1) * bytes]);
            if channels < 3 {
                [c(0); 3]
            } else {
                [c(0), c(1), c(2)]
            }
        };
        let texels = data.pixels.chunks_exact(channels * bytes);
        let image = match bytes {
            1 => {
                let t = texels
                    .map(|p| {
                        if channels < 3 {
                            [p[0]; 3]
                        } else {
                            [p[0], p[1], p[2]]
                        }
                    })
                    .collect();
                Image::from_srgb8(w, h, t)
            }
            2 => {
                let v =
                    |b: &[u8]| srgb_to_linear(u16::from_ne_bytes([b[0], b[1]]) as f32 / 65535.0);
                let t = texels.map(|p| Vec3::from(rgb(p, &v))).collect();
                Image::from_linear(w, h, t)
            }
            _ => {
                // A base colour is a reflectance: kept in [0, 1] (NaN is caught below).
                let v = |b: &[u8]| f32::from_ne_bytes([b[0], b[1], b[2], b[3]]).clamp(0.0, 1.0);
                let t = texels.map(|p| Vec3::from(rgb(p, &v))).collect();
                Image::from_linear(w, h, t)
            }
        };
        image.ok_or_else(|| "has NaN or infinite texels".to_string())
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// The linear RGB of texel (x, y), y from the top.
    #[inline]
    pub fn texel(&self, x: usize, y: usize) -> Vec3 {
        let i = y * self.width as usize + x;
        match &self.texels {
            Texels::Srgb8(t) => {
                let table = srgb8_table();
                let [r, g, b] = t[i];
                Vec3::new(table[r as usize], table[g as usize], table[b as usize])
            }
            Texels::Linear(t) => t[i],
        }
    }
}

/// Bound on texel coordinates (2^50: beyond 2^24 an f32 has no fraction left).
const LIMIT: f32 = (1u64 << 50) as f32;

/// A material's base-colour texture: the image, which TEXCOORD_n set it reads, and its sampler.
#[derive(Clone, Debug)]
pub struct Texture {
    pub image: Arc<Image>,
    pub tex_coord: u32,
    pub sampler: Sampler,
}

impl Texture {
    /// Linear RGB at texture coordinate `uv` (glTF convention: u to the right, v down from the
    /// image's top; texel centres at (i + 1/2) / size).
    #[inline]
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        let img = &*self.image;
        let (w, h) = (img.width, img.height);
        let s = self.sampler;
        // Texel coordinates bounded so that huge ones (whose fraction is 0 in f32 anyway) stay
        // finite: no inf - inf in the weights.
        let fx = (uv.x * w as f32).clamp(-LIMIT, LIMIT);
        let fy = (uv.y * h as f32).clamp(-LIMIT, LIMIT);
        match s.filter {
            Filter::Nearest => {
                let x = s.wrap_s.index(fx.floor() as i64, w);
                let y = s.wrap_t.index(fy.floor() as i64, h);
                img.texel(x, y)
            }
            Filter::Bilinear => {
                let (fx, fy) = (fx - 0.5, fy - 0.5);
                let (x0, y0) = (fx.floor(), fy.floor());
                let (ax, ay) = (fx - x0, fy - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let (xa, xb) = (s.wrap_s.index(x0, w), s.wrap_s.index(x0 + 1, w));
                let (ya, yb) = (s.wrap_t.index(y0, h), s.wrap_t.index(y0 + 1, h));
                let top = img.texel(xa, ya).lerp(img.texel(xb, ya), ax);
                let bottom = img.texel(xa, yb).lerp(img.texel(xb, yb), ax);
                top.lerp(bottom, ay)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tex(img: Image, wrap: Wrap, filter: Filter) -> Texture {
        Texture {
            image: Arc::new(img),
            tex_coord: 0,
            sampler: Sampler {
                wrap_s: wrap,
                wrap_t: wrap,
                filter,
            },
        }
    }

    #[test]
    fn srgb_decoding_matches_known_values() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        // 8-bit code 128 is linear 0.2158605 (the standard's formula).
        assert!((srgb8_table()[128] - 0.215_860_5).abs() < 1e-6);
        // The linear segment and the power segment meet continuously.
        let a = srgb_to_linear(0.04045);
        let b = srgb_to_linear(0.040_450_1);
        assert!((a - b).abs() < 1e-6);
    }

    #[test]
    fn wrap_modes_fold_indices() {
        let r: Vec<usize> = (-4..8).map(|i| Wrap::Repeat.index(i, 3)).collect();
        assert_eq!(r, [2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1]);
        let c: Vec<usize> = (-2..5).map(|i| Wrap::ClampToEdge.index(i, 3)).collect();
        assert_eq!(c, [0, 0, 0, 1, 2, 2, 2]);
        let m: Vec<usize> = (-4..9).map(|i| Wrap::MirroredRepeat.index(i, 3)).collect();
        assert_eq!(m, [2, 2, 1, 0, 0, 1, 2, 2, 1, 0, 0, 1, 2]);
        assert!(Wrap::Repeat.index(i64::MAX, 7) < 7);
        assert!(Wrap::MirroredRepeat.index(i64::MIN, 7) < 7);
    }

    #[test]
    fn bilinear_at_texel_centres_is_the_texel_and_between_them_the_mean() {
        let t: Vec<Vec3> = (0..4).map(|i| Vec3::splat(i as f32)).collect();
        let img = Image::from_linear(2, 2, t).unwrap();
        let tx = tex(img, Wrap::ClampToEdge, Filter::Bilinear);
        for (i, uv) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)]
            .into_iter()
            .enumerate()
        {
            assert_eq!(tx.sample(Vec2::new(uv.0, uv.1)), Vec3::splat(i as f32));
        }
        assert_eq!(tx.sample(Vec2::new(0.5, 0.25)), Vec3::splat(0.5));
        assert_eq!(tx.sample(Vec2::new(0.5, 0.5)), Vec3::splat(1.5));
        // Clamped: beyond the edge the edge texel.
        assert_eq!(tx.sample(Vec2::new(-3.0, 0.25)), Vec3::ZERO);
    }

    #[test]
    fn huge_coordinates_stay_in_range() {
        let img = Image::from_srgb8(3, 2, vec![[255, 0, 0]; 6]).unwrap();
        for f in [Filter::Nearest, Filter::Bilinear] {
            for w in [Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat] {
                let t = tex(img.clone(), w, f);
                for uv in [Vec2::splat(3e38), Vec2::splat(-3e38), Vec2::new(1e9, -1e9)] {
                    let c = t.sample(uv);
                    assert!((c - Vec3::X).abs().max_element() < 1e-6, "{c}");
                }
            }
        }
    }

    #[test]
    fn gltf_pixel_formats_decode_to_linear_rgb() {
        use gltf::image::{Data, Format};
        let data = |format, pixels: Vec<u8>| Data {
            pixels,
            format,
            width: 1,
            height: 1,
        };
        let code128 = 0.215_860_5;
        // Grey fills all three channels; alpha is dropped.
        let grey = Image::from_gltf(&data(Format::R8G8, vec![128, 7])).unwrap();
        assert!(
            (grey.texel(0, 0) - Vec3::splat(code128))
                .abs()
                .max_element()
                < 1e-6
        );
        let rgba = Image::from_gltf(&data(Format::R8G8B8A8, vec![255, 128, 0, 0])).unwrap();
        assert!(
            (rgba.texel(0, 0) - Vec3::new(1.0, code128, 0.0))
                .abs()
                .max_element()
                < 1e-6
        );
        // 16 bits: 32896 / 65535 is 128 / 255 exactly.
        let deep: Vec<u8> = [32896u16, 65535, 0]
            .iter()
            .flat_map(|v| v.to_ne_bytes())
            .collect();
        let d = Image::from_gltf(&data(Format::R16G16B16, deep)).unwrap();
        assert!(
            (d.texel(0, 0) - Vec3::new(code128, 1.0, 0.0))
                .abs()
                .max_element()
                < 1e-6
        );
        // Float data is already linear (and clamped to a reflectance).
        let f: Vec<u8> = [0.25f32, 2.0, -1.0]
            .iter()
            .flat_map(|v| v.to_ne_bytes())
            .collect();
        let fl = Image::from_gltf(&data(Format::R32G32B32FLOAT, f)).unwrap();
        assert_eq!(fl.texel(0, 0), Vec3::new(0.25, 1.0, 0.0));
        let nan: Vec<u8> = [f32::NAN; 3].iter().flat_map(|v| v.to_ne_bytes()).collect();
        assert!(Image::from_gltf(&data(Format::R32G32B32FLOAT, nan)).is_err());
        assert!(Image::from_gltf(&data(Format::R8G8B8, vec![1, 2])).is_err());
    }

    #[test]
    fn sizes_must_agree() {
        assert!(Image::from_srgb8(2, 2, vec![[0; 3]; 3]).is_none());
        assert!(Image::from_srgb8(0, 0, vec![]).is_none());
        assert!(Image::from_linear(1, 1, vec![Vec3::NAN]).is_none());
    }
}
