//! Tests of the image formats: round trips, the sRGB curve, atomic writes, malformed files.
use super::*;

/// A fresh, empty directory for one test.
fn test_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("lumos-image-io-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// A 7x5 gradient with values from 0 up to 50, distinct per channel.
fn gradient() -> Image {
    let (w, h) = (7, 5);
    let mut img = Image::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let t = (y * w + x) as f32 / (w * h - 1) as f32;
            img.set(x, y, [50.0 * t * t, 0.3 * t + 0.001, 0.5 * (1.0 - t)]);
        }
    }
    img
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn image_get_set() {
    let mut img = Image::new(3, 2);
    assert_eq!(img.data.len(), 18);
    assert_eq!(img.get(2, 1), [0.0; 3]);
    img.set(2, 1, [1.0, 2.0, 3.0]);
    assert_eq!(img.get(2, 1), [1.0, 2.0, 3.0]);
    assert_eq!(&img.data[15..18], &[1.0, 2.0, 3.0]);
}

#[test]
fn format_from_path_is_case_insensitive() {
    assert_eq!(
        ImageFormat::from_path(Path::new("a.EXR")).unwrap(),
        ImageFormat::Exr
    );
    assert_eq!(
        ImageFormat::from_path(Path::new("d/a.Pfm")).unwrap(),
        ImageFormat::Pfm
    );
    assert_eq!(
        ImageFormat::from_path(Path::new("a.png")).unwrap(),
        ImageFormat::Png
    );
    assert_eq!(
        ImageFormat::from_path(Path::new("a.hdr")).unwrap(),
        ImageFormat::Hdr
    );
    let e = ImageFormat::from_path(Path::new("a.tga"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("a.tga") && e.contains("`.tga`"), "{e}");
    let e = ImageFormat::from_path(Path::new("noext"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("noext") && e.contains("no file extension"),
        "{e}"
    );
}

#[test]
fn pfm_round_trip_is_bit_exact() {
    let dir = test_dir("pfm-rt");
    let path = dir.join("g.pfm");
    let img = gradient();
    write_image(&path, &img, 3.0).unwrap(); // exposure ignored
    let back = read_image(&path).unwrap();
    assert_eq!(back.width, 7);
    assert_eq!(back.height, 5);
    let bits = |i: &Image| i.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&back), bits(&img));
    let bytes = fs::read(&path).unwrap();
    assert!(bytes.starts_with(b"PF\n7 5\n-1.0\n"));
    assert_eq!(bytes.len(), b"PF\n7 5\n-1.0\n".len() + 7 * 5 * 12);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn exr_round_trip_is_bit_exact() {
    let dir = test_dir("exr-rt");
    let path = dir.join("g.exr");
    let img = gradient();
    write_image(&path, &img, -2.0).unwrap(); // exposure ignored
    let back = read_image(&path).unwrap();
    assert_eq!((back.width, back.height), (7, 5));
    let bits = |i: &Image| i.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&back), bits(&img));
    assert_eq!(&fs::read(&path).unwrap()[..4], &[0x76, 0x2f, 0x31, 0x01]);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn hdr_round_trip_within_rgbe_precision() {
    let dir = test_dir("hdr-rt");
    let path = dir.join("g.HDR");
    let img = gradient();
    write_image(&path, &img, 1.0).unwrap(); // exposure ignored
    let bytes = fs::read(&path).unwrap();
    let header = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 5 +X 7\n";
    assert!(bytes.starts_with(header));
    assert_eq!(bytes.len(), header.len() + 7 * 5 * 4);
    let back = read_image(&path).unwrap();
    assert_eq!((back.width, back.height), (7, 5));
    for (a, b) in img.data.chunks(3).zip(back.data.chunks(3)) {
        let max = a[0].max(a[1]).max(a[2]);
        for (&va, &vb) in a.iter().zip(b) {
            // Truncating RGBE: never above the original, and within one
            // mantissa step (< max/128) of it.
            assert!(
                vb <= va && va - vb < max / 128.0,
                "{va} -> {vb} (max {max})"
            );
            if va > 1e-3 && va == max {
                assert!((va - vb) / va < 1.0 / 128.0, "{va} -> {vb}");
            }
        }
    }
    // Known encodings: 1.0 = 0.5 * 2^1 -> (128, e=129); 50 -> exact.
    assert_eq!(rgbe_from_rgb(&[1.0, 0.5, 0.0]), [128, 64, 0, 129]);
    assert_eq!(rgb_from_rgbe([128, 64, 0, 129]), [1.0, 0.5, 0.0]);
    assert_eq!(
        rgb_from_rgbe(rgbe_from_rgb(&[50.0, 0.0, 0.0])),
        [50.0, 0.0, 0.0]
    );
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn hdr_clamps_nan_negative_and_huge() {
    assert_eq!(rgbe_from_rgb(&[f32::NAN, -1.0, 0.0]), [0, 0, 0, 0]);
    assert_eq!(rgbe_from_rgb(&[1.0, -3.0, f32::NAN]), [128, 0, 0, 129]);
    let max = rgbe_from_rgb(&[f32::INFINITY, f32::MAX, 1e30]);
    assert_eq!(max[..2], [255, 255]);
    assert_eq!(max[3], 255);
    assert!(rgb_from_rgbe(max)[0].is_finite());
}

#[test]
fn hdr_reads_new_style_rle() {
    let dir = test_dir("hdr-rle");
    let path = dir.join("rle.hdr");
    let mut bytes =
        b"#?RADIANCE\n# a comment\nFORMAT=32-bit_rle_rgbe\nEXPOSURE=1\n\n-Y 2 +X 8\n".to_vec();
    for row in 0..2u8 {
        bytes.extend_from_slice(&[2, 2, 0, 8]);
        // R: literal run of 8 values.
        bytes.push(8);
        bytes.extend((0..8).map(|i| 128 + i * 10 + row));
        // G: run of 5 zeros, literal of 3.
        bytes.extend_from_slice(&[128 + 5, 0, 3, 64, 65, 66]);
        // B: run of 8.
        bytes.extend_from_slice(&[128 + 8, 32]);
        // E: run of 8 with exponent 129 (values = byte / 128).
        bytes.extend_from_slice(&[128 + 8, 129]);
    }
    fs::write(&path, &bytes).unwrap();
    let img = read_image(&path).unwrap();
    assert_eq!((img.width, img.height), (8, 2));
    assert_eq!(img.get(0, 0), [1.0, 0.0, 0.25]);
    assert_eq!(img.get(7, 0), [198.0 / 128.0, 66.0 / 128.0, 0.25]);
    assert_eq!(img.get(5, 1), [179.0 / 128.0, 64.0 / 128.0, 0.25]);

    // A truncated RLE file is an error, not a panic.
    fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
    let e = read_image(&path).unwrap_err().to_string();
    assert!(e.contains("rle.hdr") && e.contains("truncated"), "{e}");
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn hdr_reads_bottom_up_and_old_rle() {
    let dir = test_dir("hdr-old");
    let path = dir.join("old.hdr");
    let mut bytes = b"#?RGBE\n\n+Y 2 +X 3\n".to_vec();
    // Stored first = bottom row: one pixel then old-style repeat x2.
    bytes.extend_from_slice(&[128, 0, 0, 129, 1, 1, 1, 2]);
    // Top row: three flat pixels.
    bytes.extend_from_slice(&[0, 128, 0, 129, 0, 0, 128, 129, 0, 0, 0, 0]);
    fs::write(&path, &bytes).unwrap();
    let img = read_image(&path).unwrap();
    assert_eq!(img.get(0, 0), [0.0, 1.0, 0.0]);
    assert_eq!(img.get(1, 0), [0.0, 0.0, 1.0]);
    assert_eq!(img.get(2, 0), [0.0, 0.0, 0.0]);
    for x in 0..3 {
        assert_eq!(img.get(x, 1), [1.0, 0.0, 0.0]);
    }
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn png_round_trip_stores_png_bytes() {
    let dir = test_dir("png-rt");
    let path = dir.join("g.png");
    let mut img = gradient();
    img.set(0, 0, [f32::NAN, -1.0, f32::INFINITY]);
    let exposure = -1.5;
    write_image(&path, &img, exposure).unwrap();
    let stored = image::open(&path).unwrap();
    assert_eq!(stored.color(), image::ColorType::Rgb8);
    let stored = stored.to_rgb8().into_raw();
    let expected: Vec<u8> = img.data.iter().map(|&v| png_byte(v, exposure)).collect();
    assert_eq!(stored, expected);
    assert_eq!(&stored[..3], &[0, 0, 255]);
    let back = read_image(&path).unwrap();
    assert_eq!((back.width, back.height), (7, 5));
    let decoded: Vec<f32> = stored
        .iter()
        .map(|&b| linear_from_srgb(f32::from(b) / 255.0))
        .collect();
    assert_eq!(back.data, decoded);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn srgb_curve_known_points() {
    let joint = 0.0031308f32;
    assert!((srgb_from_linear(joint) - 0.04045).abs() < 1e-6);
    let below = 12.92 * f64::from(joint);
    let above = 1.055 * f64::from(joint).powf(1.0 / 2.4) - 0.055;
    assert!((below - above).abs() < 1e-6, "{below} vs {above}");
    assert!((srgb_from_linear(0.5) - 0.735357).abs() < 1e-6);
    assert_eq!(srgb_from_linear(1.0), 1.0);
    assert_eq!(srgb_from_linear(0.0), 0.0);
    assert_eq!(linear_from_srgb(1.0), 1.0);
    assert!((linear_from_srgb(0.04045) - 0.0031308).abs() < 1e-6);
    assert!((linear_from_srgb(0.735357) - 0.5).abs() < 1e-6);
    for i in 0..=100 {
        let x = i as f32 / 100.0;
        assert!(
            (linear_from_srgb(srgb_from_linear(x)) - x).abs() < 1e-6,
            "{x}"
        );
    }
}

#[test]
fn png_quantizer_equals_png_byte() {
    // Random values over the whole range (and past it), several exposures, the special values.
    let mut x = 0x2545_f491_4f6c_dd1du64;
    for exposure in [0.0f32, 1.0, -1.0, 2.5, -3.25] {
        let q = PngQuantizer::new(exposure);
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = (x >> 40) as f32 / (1u64 << 24) as f32 * 1.2 - 0.05;
            assert_eq!(q.byte(v), png_byte(v, exposure), "v = {v}, exposure = {exposure}");
        }
        for v in [0.0, -0.0, -1.0, 1.0, 2.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e-9, 0.0031308] {
            assert_eq!(q.byte(v), png_byte(v, exposure), "v = {v}");
        }
    }
}

#[test]
fn png_byte_known_values() {
    assert_eq!(png_byte(0.5, 0.0), 188);
    assert_eq!(png_byte(0.25, 1.0), 188);
    assert_eq!(png_byte(1.0, -1.0), 188);
    assert_eq!(png_byte(2.0, 0.0), 255);
    assert_eq!(png_byte(1.0, 0.0), 255);
    assert_eq!(png_byte(0.0, 0.0), 0);
    assert_eq!(png_byte(-1.0, 0.0), 0);
    assert_eq!(png_byte(f32::NAN, 0.0), 0);
    assert_eq!(png_byte(f32::INFINITY, 0.0), 255);
    assert_eq!(png_byte(0.001, 0.0), 3); // linear segment: 12.92 * 0.001 * 255 = 3.29
}

#[test]
fn pfm_is_stored_bottom_row_first() {
    let dir = test_dir("pfm-order");
    let path = dir.join("rb.pfm");
    let mut img = Image::new(2, 2);
    for x in 0..2 {
        img.set(x, 0, [1.0, 0.0, 0.0]); // top: red
        img.set(x, 1, [0.0, 0.0, 1.0]); // bottom: blue
    }
    write_image(&path, &img, 0.0).unwrap();
    let bytes = fs::read(&path).unwrap();
    let header = b"PF\n2 2\n-1.0\n";
    assert_eq!(&bytes[..header.len()], header);
    let f = |i: usize| {
        let o = header.len() + 4 * i;
        f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap())
    };
    assert_eq!(
        [f(0), f(1), f(2)],
        [0.0, 0.0, 1.0],
        "first stored pixel is blue"
    );
    assert_eq!(
        [f(6), f(7), f(8)],
        [1.0, 0.0, 0.0],
        "last row stored is red"
    );
    assert_eq!(read_image(&path).unwrap(), img);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn pfm_reader_variants() {
    let dir = test_dir("pfm-variants");
    // Big-endian, odd whitespace and CRLF in the header.
    let path = dir.join("be.pfm");
    let mut bytes = b"PF \t\n 2   1\r\n  1.0\r\n".to_vec();
    for v in [1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0] {
        bytes.extend_from_slice(&v.to_be_bytes());
    }
    fs::write(&path, &bytes).unwrap();
    let img = read_image(&path).unwrap();
    assert_eq!(img.data, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    // Greyscale, two rows, bottom first.
    let path = dir.join("grey.pfm");
    let mut bytes = b"Pf\n1 2\n-1\n".to_vec();
    bytes.extend_from_slice(&0.25f32.to_le_bytes()); // bottom
    bytes.extend_from_slice(&0.75f32.to_le_bytes()); // top
    fs::write(&path, &bytes).unwrap();
    let img = read_image(&path).unwrap();
    assert_eq!(img.get(0, 0), [0.75; 3]);
    assert_eq!(img.get(0, 1), [0.25; 3]);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bad_files_give_errors_not_panics() {
    let dir = test_dir("bad");
    let cases: &[(&str, &[u8], &str)] = &[
        ("trunc.pfm", b"PF\n2 2\n-1.0\n\0\0\0\0\0\0\0\0", "truncated"),
        ("garbage.pfm", b"\x89\x12garbage\xff\xfe", "bad PFM header"),
        ("empty.pfm", b"", "bad PFM header"),
        ("noscale.pfm", b"PF\n2 2\n", "missing scale"),
        ("zero.pfm", b"PF\n0 2\n-1.0\n", "zero image size"),
        (
            "zeroscale.pfm",
            b"PF\n1 1\n0.0\n\0\0\0\0\0\0\0\0\0\0\0\0",
            "scale",
        ),
        (
            "huge.pfm",
            b"PF\n18446744073709551615 18446744073709551615\n-1.0\n",
            "too large",
        ),
        (
            "long.pfm",
            b"PF\n1 1\n-1.0\n\0\0\0\0\0\0\0\0\0\0\0\0xx",
            "wrong size",
        ),
        ("neg.pfm", b"PF\n-1 2\n-1.0\n", "invalid width"),
        ("garbage.hdr", b"not an hdr file", "signature"),
        ("nores.hdr", b"#?RADIANCE\n\n", "resolution"),
        (
            "xyze.hdr",
            b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 1\n\0\0\0\0",
            "xyze",
        ),
        (
            "trunc.hdr",
            b"#?RADIANCE\n\n-Y 2 +X 2\n\x80\x80\x80\x81",
            "truncated",
        ),
        (
            "huge.hdr",
            b"#?RADIANCE\n\n-Y 99999999 +X 99999999\n",
            "too large",
        ),
        ("zero.hdr", b"#?RADIANCE\n\n-Y 0 +X 4\n", "zero image size"),
        (
            "garbage.exr",
            b"\x76\x2f\x31\x01garbage garbage garbage",
            "OpenEXR",
        ),
        ("empty.exr", b"", "OpenEXR"),
        ("garbage.png", b"\x89PNG\r\n\x1a\nnope", "PNG"),
    ];
    for (name, bytes, needle) in cases {
        let path = dir.join(name);
        fs::write(&path, bytes).unwrap();
        let e = read_image(&path).expect_err(name).to_string();
        assert!(e.contains(name) && e.contains(needle), "{name}: {e}");
    }
    // Truncating a valid EXR anywhere is an error, not a panic.
    let exr = dir.join("ok.exr");
    write_image(&exr, &gradient(), 0.0).unwrap();
    let full = fs::read(&exr).unwrap();
    for cut in [8, full.len() / 2, full.len() - 1] {
        let path = dir.join("cut.exr");
        fs::write(&path, &full[..cut]).unwrap();
        assert!(read_image(&path).is_err(), "cut at {cut}");
    }
    let e = read_image(&dir.join("missing.pfm"))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("cannot read ") && e.contains("missing.pfm"),
        "{e}"
    );
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn write_refuses_bad_images() {
    let dir = test_dir("bad-images");
    let path = dir.join("x.pfm");
    let e = write_image(&path, &Image::new(0, 3), 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("x.pfm") && e.contains("zero size"), "{e}");
    let img = Image {
        width: 2,
        height: 2,
        data: vec![0.0; 11],
    };
    let e = write_image(&path, &img, 0.0).unwrap_err().to_string();
    assert!(e.contains("x.pfm") && e.contains("11 values"), "{e}");
    let img = Image {
        width: usize::MAX,
        height: 3,
        data: vec![],
    };
    assert!(write_image(&path, &img, 0.0).is_err());
    assert!(names_in(&dir).is_empty());
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn atomic_write_into_missing_directory_fails_naming_path() {
    let dir = test_dir("missing-dir");
    let path = dir.join("no/such/dir/out.exr");
    let e = write_image(&path, &gradient(), 0.0).unwrap_err();
    assert!(matches!(e, ImageError::Io { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.starts_with("cannot write ") && msg.contains("no/such/dir/out.exr"),
        "{msg}"
    );
    assert!(names_in(&dir).is_empty());
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn atomic_write_leaves_no_temporary_and_replaces_target() {
    let dir = test_dir("no-temp");
    for name in ["a.exr", "a.pfm", "a.png", "a.hdr"] {
        let path = dir.join(name);
        fs::write(&path, b"old contents").unwrap();
        write_image(&path, &gradient(), 0.0).unwrap();
        assert_ne!(fs::read(&path).unwrap(), b"old contents");
        assert_eq!(read_image(&path).unwrap().width, 7);
    }
    assert_eq!(names_in(&dir), vec!["a.exr", "a.hdr", "a.pfm", "a.png"]);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn failed_write_keeps_target_untouched() {
    let dir = test_dir("untouched");
    let path = dir.join("keep.pfm");
    fs::write(&path, b"precious").unwrap();
    let bad = Image {
        width: 2,
        height: 2,
        data: vec![0.0; 3],
    };
    assert!(write_image(&path, &bad, 0.0).is_err());
    assert_eq!(fs::read(&path).unwrap(), b"precious");
    // The target is a directory: the rename fails, the temporary goes.
    let target = dir.join("sub.pfm");
    fs::create_dir(&target).unwrap();
    fs::write(target.join("inner"), b"x").unwrap();
    let e = write_image(&target, &gradient(), 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("sub.pfm"), "{e}");
    assert_eq!(names_in(&dir), vec!["keep.pfm", "sub.pfm"]);
    fs::remove_dir_all(dir).unwrap();
}

#[test]
fn unsupported_extension_fails_and_creates_nothing() {
    let dir = test_dir("bad-ext");
    let path = dir.join("out.tga");
    let e = write_image(&path, &gradient(), 0.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "cannot write {}: unsupported extension `.tga` (expected .exr, .pfm, .png or .hdr)",
            path.display()
        )
    );
    let e = write_image(&dir.join("out"), &gradient(), 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no file extension"), "{e}");
    assert!(names_in(&dir).is_empty());
    let e = read_image(&dir.join("in.jpg")).unwrap_err().to_string();
    assert!(e.starts_with("cannot read ") && e.contains("`.jpg`"), "{e}");
    fs::remove_dir_all(dir).unwrap();
}

/// The Mitsuba reference render the repository carries (tests/data/README.md).
fn mitsuba_reference() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/cornell-box-mitsuba.pfm")
}

#[test]
fn reads_mitsuba_reference_pfm() {
    let img = read_image(&mitsuba_reference()).unwrap();
    assert_eq!((img.width, img.height), (256, 256));
    assert_eq!(img.data.len(), 256 * 256 * 3);
    assert!(img.data.iter().all(|v| v.is_finite() && *v >= 0.0));
    let mean = img.data.iter().map(|&v| f64::from(v)).sum::<f64>() / img.data.len() as f64;
    assert!(mean > 0.0, "reference image is black");
    // Round trip through our own writer is bit-exact.
    let dir = test_dir("mitsuba");
    let copy = dir.join("copy.pfm");
    write_image(&copy, &img, 0.0).unwrap();
    assert_eq!(read_image(&copy).unwrap(), img);
    fs::remove_dir_all(dir).unwrap();
}
