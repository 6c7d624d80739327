//! Partial films: the exact accumulators of a range of sample indices, as an OpenEXR file that is
//! also an ordinary image (what `lumos render --samples A..B`, `--checkpoint` and the Ray workers
//! write, and what `lumos merge` and `--resume` read; docs/long-renders.md).
//!
//! The file has one part, scan lines, ZIP compression. Its `R`, `G`, `B` channels (f32) are the
//! image of the samples it holds, and `<aov>.R` … those of its AOV layers, so any EXR viewer
//! shows it. The channels that merging needs are 32-bit unsigned integers, each 64-bit
//! fixed-point sum split in two (`….hi`, `….lo`, two's complement) and each 128-bit one in four
//! (`….0` least significant … `….3`):
//!
//! - `lumos.weight` — Σ w per pixel;
//! - `lumos.sum.<layer>.<R|G|B>` — Σ w·v per layer (`image`, then the AOV names);
//! - `lumos.splat.<layer>.<R|G|B>` — the light-tracing splats (bdpt only);
//! - `lumos.square.<R|G|B>` and `lumos.weight2` — Σ w·v² and Σ w² of the image (when the film
//!   keeps its variance: `--target-rmse`).
//!
//! String attributes name what was rendered: `lumos.partial` (the format's version, 1),
//! `lumos.spp` (the render's samples per pixel, which the sampler stratifies over),
//! `lumos.samples` (the indices held, `0..16,32..48`), `lumos.filter`, `lumos.layers`,
//! `lumos.size` (the image, `640x480`), `lumos.region` (the pixels whose samples it holds,
//! `x0,y0,x1,y1`: the image, or a tile) and `lumos.window` (the pixels its channels cover: the
//! region, or the whole image for a film of splats),
//! `lumos.scene` (its name) and `lumos.render` (a hash of the scene and every setting that
//! changes a sample: films of different renders are never merged).

use crate::image_io::{check_exr_header, malformed, write_atomically, ImageError, Operation};
use lumos_core::film::{Accumulators, Film, FixedColor, Filter, SampleSet, Window};
use lumos_core::integrator::AOV_NAMES;
use std::io::Cursor;
use std::path::Path;

/// The format version written in `lumos.partial`.
const VERSION: &str = "1";

/// A partial film and what it was rendered from.
#[derive(Clone, Debug, PartialEq)]
pub struct Partial {
    /// The accumulators.
    pub film: Film,
    /// The identity of the render ([`render_id`]): equal for every part of one render.
    pub render: String,
    /// The scene's name, for messages.
    pub scene: String,
}

/// FNV-1a, 64 bits, as 16 hex digits: stable across versions and platforms (std's hasher is not).
fn fnv(parts: &[&[u8]]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for b in part.iter().chain(&[0u8]) {
            h = (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// The identity of a scene description: a hash of its JSON value, written compactly (the same
/// for a file, the dict Python loads from it and a built-in scene's text).
pub fn scene_key(value: &serde_json::Value) -> String {
    fnv(&[value.to_string().as_bytes()])
}

/// The identity of a render: a hash of `scene_key` ([`scene_key`], or for an imported file a
/// hash of its bytes) and of every setting that changes a sample (`clamp` among them). Mesh and
/// texture files are not hashed: changing one between the parts of a render is not detected.
pub fn render_id(scene_key: &str, config: &crate::RenderConfig, clamp: Option<f32>) -> String {
    let c = config;
    let mut settings = format!(
        "{}x{} {:?} spp {} seed {} {:?} depth {:?} light_samples {} spectral {} xyz {} clamp {:?} sampler {}",
        c.width, c.height, c.filter, c.spp, c.seed, c.integrator, c.max_depth, c.light_samples, c.spectral, c.response.xyz, clamp.map(f32::to_bits), c.sampler.name()
    );
    // `--white-balance` changes every sample without changing the scene's text (added only when
    // there is one, so that the ids of renders without stay what they were).
    if let Some(w) = c.response.white {
        settings += &format!(" white {:?}", w.map(f64::to_bits));
    }
    fnv(&[scene_key.as_bytes(), settings.as_bytes()])
}

/// The identity of a file's bytes (for imported scenes: [`render_id`]).
pub fn bytes_key(bytes: &[u8]) -> String {
    fnv(&[bytes])
}

/// Names of a film's layers: `image`, then the AOVs.
fn layer_names(layers: usize) -> Vec<&'static str> {
    std::iter::once("image").chain(AOV_NAMES).take(layers).collect()
}

const CHANNELS: [&str; 3] = ["R", "G", "B"];

/// The bytes of the OpenEXR file of `film`, of the render `render` ([`render_id`]) of the scene
/// named `scene`. Errors name the file `path`.
pub fn partial_bytes(path: &Path, film: &Film, render: &str, scene: &str) -> Result<Vec<u8>, ImageError> {
    use exr::prelude::{AnyChannel, AnyChannels, AttributeValue, Encoding, FlatSamples, Image, Layer, LayerAttributes, SmallVec, Text, WritableImage};
    let (w, h) = (film.window.width(), film.window.height());
    let pixels = w * h;
    if pixels == 0 {
        return Err(ImageError::InvalidImage { path: path.to_path_buf(), reason: "a partial film of zero size".into() });
    }
    let names = layer_names(film.layers());
    let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
    let mut f32_channel = |name: String, values: Vec<f32>| channels.push(AnyChannel::new(name.as_str(), FlatSamples::F32(values)));
    for (l, name) in names.iter().enumerate() {
        let layer = film.layer(l).map_err(|e| ImageError::InvalidImage { path: path.to_path_buf(), reason: e.to_string() })?;
        for (c, channel) in CHANNELS.iter().enumerate() {
            let key = if l == 0 { channel.to_string() } else { format!("{name}.{channel}") };
            f32_channel(key, layer.iter().map(|p| p.to_array()[c]).collect());
        }
    }
    let mut u32_channels = |name: &str, words: Vec<Vec<u32>>| {
        let suffixes: &[&str] = if words.len() == 2 { &["lo", "hi"] } else { &["0", "1", "2", "3"] };
        for (suffix, data) in suffixes.iter().zip(words) {
            channels.push(AnyChannel::new(format!("{name}.{suffix}").as_str(), FlatSamples::U32(data)));
        }
    };
    let split64 = |values: &mut dyn Iterator<Item = i64>| {
        let (mut lo, mut hi) = (Vec::with_capacity(pixels), Vec::with_capacity(pixels));
        for v in values {
            lo.push(v as u64 as u32);
            hi.push((v as u64 >> 32) as u32);
        }
        vec![lo, hi]
    };
    let acc = &film.acc;
    u32_channels("lumos.weight", split64(&mut acc.weights.iter().copied()));
    let layers = film.layers();
    let sum_channel = |sums: &[FixedColor], l: usize, c: usize| split64(&mut (0..pixels).map(|i| sums[i * layers + l][c]));
    for (l, name) in names.iter().enumerate() {
        for (c, channel) in CHANNELS.iter().enumerate() {
            u32_channels(&format!("lumos.sum.{name}.{channel}"), sum_channel(&acc.sums, l, c));
            if !film.splats.is_empty() {
                u32_channels(&format!("lumos.splat.{name}.{channel}"), sum_channel(&film.splats, l, c));
            }
        }
    }
    if film.has_variance() {
        for (c, channel) in CHANNELS.iter().enumerate() {
            let words = (0..4).map(|k| acc.squares.iter().map(|s| (s[c] as u128 >> (32 * k)) as u32).collect()).collect();
            u32_channels(&format!("lumos.square.{channel}"), words);
        }
        u32_channels("lumos.weight2", split64(&mut acc.weights2.iter().copied()));
    }
    let mut attributes = LayerAttributes::default();
    let mut text = |k: &str, v: &str| {
        attributes.other.insert(Text::from(k), AttributeValue::Text(Text::from(v)));
    };
    text("lumos.partial", VERSION);
    text("lumos.spp", &film.spp.to_string());
    text("lumos.samples", &film.samples.to_string());
    text("lumos.filter", Filter::name(&film.filter));
    text("lumos.size", &format!("{}x{}", film.width, film.height));
    text("lumos.window", &film.window.to_string());
    text("lumos.region", &film.region.to_string());
    text("lumos.layers", &names.join(","));
    text("lumos.render", render);
    text("lumos.scene", &ascii(scene));
    let layer = Layer::new((w, h), attributes, Encoding::SMALL_LOSSLESS, AnyChannels::sort(SmallVec::from_vec(channels)));
    let mut out = Cursor::new(Vec::new());
    Image::from_layer(layer).write().to_buffered(&mut out).map_err(|source| ImageError::Exr { path: path.to_path_buf(), op: Operation::Write, source })?;
    Ok(out.into_inner())
}

/// `s` with anything but printable ASCII replaced by `?` (EXR text attributes are bytes).
fn ascii(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_graphic() || c == ' ' { c } else { '?' }).collect()
}

/// Writes the partial film `film` to `path` atomically (a reader never sees half a file); see
/// [`partial_bytes`].
pub fn write_partial(path: &Path, film: &Film, render: &str, scene: &str) -> Result<(), ImageError> {
    write_atomically(path, &partial_bytes(path, film, render, scene)?)
}

/// Reads the partial film at `path`.
pub fn read_partial(path: &Path) -> Result<Partial, ImageError> {
    let bytes = std::fs::read(path).map_err(|source| ImageError::Io { path: path.to_path_buf(), op: Operation::Read, source })?;
    partial_from_bytes(path, bytes)
}

/// The partial film in `bytes` (the contents of the file `path`, which errors name).
pub fn partial_from_bytes(path: &Path, bytes: Vec<u8>) -> Result<Partial, ImageError> {
    use exr::prelude::{read, AttributeValue, FlatSamples, ReadChannels, ReadLayers, Text};
    check_exr_header(path, &bytes)?;
    let decode = move || read().no_deep_data().largest_resolution_level().all_channels().first_valid_layer().all_attributes().from_buffered(Cursor::new(bytes));
    let image = std::panic::catch_unwind(std::panic::AssertUnwindSafe(decode))
        .map_err(|_| malformed(path, "the OpenEXR decoder failed on corrupt data"))?
        .map_err(|source| ImageError::Exr { path: path.to_path_buf(), op: Operation::Read, source })?;
    let layer = &image.layer_data;
    let bad = |reason: String| malformed(path, reason);
    let attribute = |key: &str| -> Result<String, ImageError> {
        let value = layer.attributes.other.get(&Text::from(key)).or_else(|| image.attributes.other.get(&Text::from(key)));
        match value {
            Some(AttributeValue::Text(t)) => Ok(t.to_string()),
            Some(_) => Err(bad(format!("the attribute `{key}` is not text"))),
            None => Err(bad(format!("not a lumos partial film: it has no `{key}` attribute (write one with `lumos render --samples A..B -o FILE.exr`)"))),
        }
    };
    let version = attribute("lumos.partial")?;
    if version != VERSION {
        return Err(bad(format!("a partial film of format version {version}; this lumos reads version {VERSION}")));
    }
    let spp: u32 = attribute("lumos.spp")?.parse().ok().filter(|&n| n > 0).ok_or_else(|| bad("`lumos.spp` is not a positive sample count".into()))?;
    let samples: SampleSet = attribute("lumos.samples")?.parse().map_err(|e| bad(format!("`lumos.samples`: {e}")))?;
    let filter_text = attribute("lumos.filter")?;
    let Some(filter) = Filter::from_name(&filter_text) else {
        return Err(bad(format!("`lumos.filter` is `{filter_text}`; expected one of {}", Filter::ALL.map(|f| f.name()).join(", "))));
    };
    let names_text = attribute("lumos.layers")?;
    let names: Vec<&str> = names_text.split(',').collect();
    let layers = names.len();
    if layers > 1 + AOV_NAMES.len() || names != layer_names(layers) {
        return Err(bad(format!("`lumos.layers` is `{names_text}`; expected `image` then AOVs in the order {}", AOV_NAMES.join(","))));
    }
    let size = attribute("lumos.size")?;
    let (width, height) = size.split_once('x').and_then(|(a, b)| Some((a.parse::<usize>().ok()?, b.parse::<usize>().ok()?))).filter(|&(a, b)| a > 0 && b > 0).ok_or_else(|| bad(format!("`lumos.size` is `{size}`; expected WIDTHxHEIGHT")))?;
    let window: Window = attribute("lumos.window")?.parse().map_err(|e| bad(format!("`lumos.window`: {e}")))?;
    let region: Window = attribute("lumos.region")?.parse().map_err(|e| bad(format!("`lumos.region`: {e}")))?;
    if !Window::full(width, height).contains(&window) || !window.contains(&region) {
        return Err(bad(format!("the region {region} and window {window} do not lie inside each other and the {width}x{height} image")));
    }
    let (w, h) = (layer.size.width(), layer.size.height());
    if (w, h) != (window.width(), window.height()) {
        return Err(bad(format!("the channels are {w}x{h}, but the window {window} is {}x{}", window.width(), window.height())));
    }
    let pixels = w * h;
    let channel = |name: &str| -> Result<&Vec<u32>, ImageError> {
        let found = layer.channel_data.list.iter().find(|c| c.name == *name).ok_or_else(|| bad(format!("the channel `{name}` is missing")))?;
        match &found.sample_data {
            FlatSamples::U32(v) if v.len() == pixels => Ok(v),
            _ => Err(bad(format!("the channel `{name}` is not 32-bit unsigned integers of the image's size"))),
        }
    };
    let has = |name: &str| layer.channel_data.list.iter().any(|c| c.name == *name);
    let read64 = |name: &str| -> Result<Vec<i64>, ImageError> {
        let (lo, hi) = (channel(&format!("{name}.lo"))?, channel(&format!("{name}.hi"))?);
        Ok(lo.iter().zip(hi).map(|(&lo, &hi)| ((u64::from(hi) << 32) | u64::from(lo)) as i64).collect())
    };
    let read_layers = |prefix: &str| -> Result<Vec<FixedColor>, ImageError> {
        let mut out = vec![[0i64; 3]; pixels * layers];
        for (l, name) in names.iter().enumerate() {
            for (c, ch) in CHANNELS.iter().enumerate() {
                for (i, v) in read64(&format!("{prefix}.{name}.{ch}"))?.into_iter().enumerate() {
                    out[i * layers + l][c] = v;
                }
            }
        }
        Ok(out)
    };
    let weights = read64("lumos.weight")?;
    // A pixel's weight sum is negative only under a filter with negative lobes.
    if !filter.has_negative_lobes() && weights.iter().any(|&w| w < 0) {
        return Err(bad(format!("`lumos.weight` holds a negative weight, which the {} filter never gives", filter.name())));
    }
    let sums = read_layers("lumos.sum")?;
    let splats = if has("lumos.splat.image.R.lo") { read_layers("lumos.splat")? } else { Vec::new() };
    if !splats.is_empty() && window != Window::full(width, height) {
        return Err(bad("a film with light-tracing splats covers the whole image".into()));
    }
    let (squares, weights2) = if has("lumos.weight2.lo") {
        let mut squares = vec![[0i128; 3]; pixels];
        for (c, ch) in CHANNELS.iter().enumerate() {
            let words = (0..4).map(|k| channel(&format!("lumos.square.{ch}.{k}"))).collect::<Result<Vec<_>, _>>()?;
            for (i, s) in squares.iter_mut().enumerate() {
                s[c] = (0..4).fold(0u128, |acc, k| acc | (u128::from(words[k][i]) << (32 * k))) as i128;
            }
        }
        (squares, read64("lumos.weight2")?)
    } else {
        (Vec::new(), Vec::new())
    };
    let film = Film { width, height, filter, spp, samples, region, window, acc: Accumulators { layers, sums, weights, squares, weights2 }, splats };
    Ok(Partial { film, render: attribute("lumos.render")?, scene: attribute("lumos.scene")? })
}

impl Partial {
    /// Adds `other` (named `name` in errors; this one `this`): refused, and this one unchanged,
    /// when it is from another render or the films do not add ([`Film::add_film`]).
    pub fn add(&mut self, this: &str, other: &Partial, name: &str) -> Result<(), String> {
        if other.render != self.render {
            return Err(format!("{name} is from another render than {this} (scene `{}` vs `{}`, or other settings: render ids {} and {})", other.scene, self.scene, other.render, self.render));
        }
        self.film.add_film(&other.film).map_err(|e| format!("{name} cannot be merged with {this}…: {e}"))
    }
}

/// The sum of partial films of one render (`sources` name them in errors): refused when they
/// come from different renders or hold a sample index twice.
pub fn merge(parts: Vec<(String, Partial)>) -> Result<Partial, String> {
    let mut parts = parts.into_iter();
    let (first_name, mut total) = parts.next().ok_or("no partial film to merge")?;
    for (name, p) in parts {
        total.add(&first_name, &p, &name)?;
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;
    use lumos_core::color::Color;

    fn film_with(variance: bool, splats: bool, layers: usize) -> Film {
        let mut film = Film::new(5, 3, Filter::Gaussian, layers, 64, variance, splats).unwrap();
        let mut t = film.tile(0, 0, 5, 3).unwrap();
        for (k, (x, y)) in [(0, 0), (4, 2), (2, 1), (2, 1)].into_iter().enumerate() {
            let v = [Color::new(1.0e6, -0.25, 3.0e-7 * k as f32); 8];
            t.add_sample(x, y, 1.0, &v[..layers]);
        }
        film.add_tile(&t);
        if splats {
            film.add_splats(&[lumos_core::film::Splat { pixel: 7, layer: 0, value: Color::new(-3.0, 2.0e9, 0.5) }]);
        }
        film.samples = "0..4,9..12".parse().unwrap();
        film
    }

    /// Every accumulator comes back exactly, with and without variance, splats and AOVs.
    #[test]
    fn partial_films_round_trip_exactly() {
        let path = Path::new("part.exr");
        let mut tile = Film::new_in(7, 6, Filter::Gaussian, 8, 16, true, false, Window { x0: 2, y0: 1, x1: 5, y1: 3 }).unwrap();
        let mut t = tile.tile(2, 1, 5, 3).unwrap();
        t.add_sample(3, 2, 1.0, &[Color::new(0.5, 2.0, 1.0e-3); 8]);
        tile.add_tile(&t);
        tile.samples = SampleSet::of(3..9);
        assert_eq!(tile.window, tile.region);
        let p = Partial { film: tile, render: "r".into(), scene: "s".into() };
        assert_eq!(partial_from_bytes(path, partial_bytes(path, &p.film, &p.render, &p.scene).unwrap()).unwrap(), p, "a tile");
        // A signed filter's pixel may hold a negative weight sum.
        let mut signed = Film::new(3, 2, Filter::Lanczos, 1, 4, false, false).unwrap();
        let mut t = signed.tile(0, 0, 3, 2).unwrap();
        t.add_sample(1, 1, -1.845, &[Color::new(0.5, 2.0, 1.0e-3)]);
        signed.add_tile(&t);
        signed.samples = SampleSet::of(0..1);
        let p = Partial { film: signed, render: "r".into(), scene: "s".into() };
        assert_eq!(partial_from_bytes(path, partial_bytes(path, &p.film, &p.render, &p.scene).unwrap()).unwrap(), p, "a signed weight");
        for (variance, splats, layers) in [(false, false, 1), (true, false, 1), (true, true, 8), (false, true, 8)] {
            let p = Partial { film: film_with(variance, splats, layers), render: "0123456789abcdef".into(), scene: "cornell-box".into() };
            let back = partial_from_bytes(path, partial_bytes(path, &p.film, &p.render, &p.scene).unwrap()).unwrap();
            assert_eq!(back, p, "variance {variance}, splats {splats}, layers {layers}");
        }
    }

    #[test]
    fn a_plain_exr_is_refused_with_what_to_do() {
        let path = Path::new("plain.exr");
        let image = crate::image_io::Image { width: 2, height: 2, data: vec![0.5; 12] };
        let e = partial_from_bytes(path, crate::image_io::exr_bytes(&image).unwrap()).unwrap_err().to_string();
        assert!(e.contains("plain.exr") && e.contains("not a lumos partial film") && e.contains("--samples"), "{e}");
    }

    #[test]
    fn merging_refuses_other_renders_and_repeated_samples() {
        let p = |render: &str, samples: &str| {
            let mut film = film_with(false, false, 1);
            film.samples = samples.parse().unwrap();
            (format!("{samples}.exr"), Partial { film, render: render.into(), scene: "s".into() })
        };
        assert!(merge(vec![p("a", "0..4"), p("b", "4..8")]).unwrap_err().contains("from another render"));
        assert!(merge(vec![p("a", "0..4"), p("a", "2..8")]).unwrap_err().contains("both films hold samples 2..4"));
        assert_eq!(merge(vec![p("a", "0..4"), p("a", "4..8")]).unwrap().film.samples.to_string(), "0..8");
    }
}
