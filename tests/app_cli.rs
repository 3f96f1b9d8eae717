//! The command line as a user meets it: an interrupted render keeps its work; image files and
//! `compare`.

mod common;

use std::process::Command;
use std::time::Duration;

/// Ctrl-C (SIGINT) during a long render: the iterations done are written, and the exit code says the
/// render was interrupted.
#[test]
fn interrupted_render_keeps_its_work() {
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cesta-interrupt-{}.pfm", std::process::id()));
    let _ = std::fs::remove_file(&out);
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell-box.toml");
    let mut command = Command::new(env!("CARGO_BIN_EXE_cesta"));
    command.args(["render", scene, "--spp", "1000000", "--resolution", "32x32", "-q", "--out"]).arg(&out).stderr(std::process::Stdio::piped());
    common::default_signal(&mut command, libc::SIGINT);
    let mut child = command.spawn().unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    assert!(common::wait_at_most(&mut child, Duration::from_secs(60)), "the render did not stop on SIGINT within 60 s");
    let result = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    let img = cesta::film::Image::load(&out).expect("the interrupted render wrote its image");
    assert!(img.mean().max_element() > 0.0);
    let _ = std::fs::remove_file(&out);
}

/// Images round-trip through PFM and EXR exactly, and through PNG within 8-bit sRGB quantisation;
/// `compare` reports the RMSE it should.
#[test]
fn image_formats_round_trip_and_compare() {
    use cesta::film::{compare, Image};
    use glam::Vec3A;
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cesta-images-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (w, h) = (7u32, 5u32);
    let pixels: Vec<Vec3A> = (0..w * h).map(|i| Vec3A::new(i as f32 / 40.0, 0.5 + (i % 3) as f32 * 0.1, 2.5 * (i % 2) as f32)).collect();
    let img = Image { width: w, height: h, pixels };
    for ext in ["pfm", "exr"] {
        let p = dir.join(format!("a.{ext}"));
        img.save(&p).unwrap();
        let back = Image::load(&p).unwrap();
        assert_eq!(back, img, "{ext} must round-trip exactly");
    }
    let p = dir.join("a.png");
    img.save(&p).unwrap();
    let back = Image::load(&p).unwrap();
    for (a, b) in img.pixels.iter().zip(&back.pixels) {
        for c in 0..3 {
            let clamped = a[c].clamp(0.0, 1.0);
            assert!((clamped - b[c]).abs() < 0.01, "png: {} vs {}", a[c], b[c]);
        }
    }
    // A constant offset of 0.25 in every channel: RMSE 0.25, means differ by 0.25.
    let shifted = Image { pixels: img.pixels.iter().map(|p| *p + Vec3A::splat(0.25)).collect(), ..img.clone() };
    let c = compare(&shifted, &img).unwrap();
    assert!((c.rmse - 0.25).abs() < 1e-6, "{}", c.rmse);
    assert!(((c.mean_a - c.mean_b) - Vec3A::splat(0.25)).abs().max_element() < 1e-5);
    let out = Command::new(env!("CARGO_BIN_EXE_cesta")).arg("compare").arg(dir.join("a.pfm")).arg(dir.join("a.exr")).output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("rmse       0.000000"), "{}", String::from_utf8_lossy(&out.stdout));
    let small = Image { width: 1, height: 1, pixels: vec![Vec3A::ONE] };
    assert!(compare(&small, &img).is_err(), "images of different sizes cannot be compared");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `cesta techniques` writes the labelled figure and every technique image on its own, and
/// `render --technique` gives the same image as the one in the figure's folder (same seed).
#[test]
fn techniques_figure_and_single_technique_render() {
    use cesta::film::Image;
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cesta-techniques-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell-box.toml");
    let fig = dir.join("fig.png");
    let out = Command::new(env!("CARGO_BIN_EXE_cesta"))
        .args(["techniques", scene, "--spp", "2", "--resolution", "24x24", "--max-k", "3", "-q", "--format", "pfm", "--out"])
        .arg(&fig)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let figure = Image::load(&fig).unwrap();
    assert!(figure.width > 5 * 24 && figure.height > 4 * 24, "{}×{}", figure.width, figure.height);
    // k = 2: (0,3) (1,2) (2,1); k = 3: (0,4) … (3,1); each weighted and not.
    let mut count = 0;
    for k in 2..=3u32 {
        for s in 0..=k {
            for w in ["mis", "unweighted"] {
                let f = dir.join("fig").join(format!("k{k}-s{s}-t{}-{w}.pfm", k + 1 - s));
                assert!(f.exists(), "{}", f.display());
                count += 1;
            }
        }
    }
    assert_eq!(count, 14);
    let single = dir.join("s2t2.pfm");
    let out = Command::new(env!("CARGO_BIN_EXE_cesta"))
        .args(["render", scene, "--algo", "bdpt", "--technique", "2,2", "--spp", "2", "--resolution", "24x24", "-q", "--out"])
        .arg(&single)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let a = Image::load(&single).unwrap();
    let b = Image::load(&dir.join("fig").join("k3-s2-t2-mis.pfm")).unwrap();
    assert_eq!(a, b);
    assert!(a.mean().max_element() > 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}
