//! `artuga render`: synthetic visual, thermal and LiDAR data of a design, with its truth.

use super::Failure;
use super::inputs::overlay;
use super::inputs::{read_camera, read_text};
use artuga::designs::template as config;
use artuga::error::Error;
use artuga::model::transform::matrix_rows;
use clap::Args;
use std::path::PathBuf;

/// `artuga render [MODALITY] (--design MANIFEST [--kind K] | --kind K | --dict D --id N --size S
/// [--kit]) --distance M [pose] --out IMG`.
///
/// One convention for every design and modality (DESIGN.md's frames): the design's own frame
/// (a marker's or board's: centre origin, x right, y up as printed, z out of the face; the
/// array's g: footprint centre on the ground, z up) is placed facing the camera, its origin at
/// (--x, --y, --distance) in the camera frame (OpenCV's: x right, y down, z forward), then
/// turned about its own axes: --tilt about x, --yaw about y, --roll about z.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// visual, thermal or lidar (the same as --modality; `artuga render lidar …`).
    #[arg(value_name = "MODALITY")]
    pub which: Option<String>,
    /// A `manifest.json` written by `artuga make`; --kind picks one of its designs (default: the
    /// first).
    #[arg(long)]
    pub design: Option<PathBuf>,
    /// marker, artuga (the fabrication kit), board (printed in visual, its heated-bed kit in
    /// thermal) or array (visual only): the design of --design's manifest to render, or without
    /// --design the default design of that kind [default: the manifest's first; marker].
    #[arg(long)]
    pub kind: Option<String>,
    /// Dictionary (without --design) [default: 4x4_50].
    #[arg(long)]
    pub dict: Option<String>,
    /// Marker id (without --design) [default: 0].
    #[arg(long)]
    pub id: Option<usize>,
    /// Marker side with a unit (without --design) [default: 220mm].
    #[arg(long)]
    pub size: Option<String>,
    /// Render the ArTuga fabrication stack (aluminium, cork, tape) instead of a printed marker
    /// (the same as --kind artuga).
    #[arg(long)]
    pub kit: bool,
    /// Camera file (OpenCV or ROS YAML); default: the preset of the modality.
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// visual (1440x1080, 45 deg), thermal (640x512, 50 deg) or lidar (a cloud file; the
    /// sensor looks down at the design resting on the ground; --sensor picks the model).
    #[arg(long, default_value = "visual")]
    pub modality: String,
    /// Distance of the design's origin along the optical axis (metres; lidar: along the
    /// sensor's forward axis, which looks down: its height above the marker's face).
    #[arg(long)]
    pub distance: f64,
    /// LiDAR model: os0-32, os0-64, os0-128, os1-32, os1-64, os1-128, os2-32, os2-64, os2-128
    /// (Ouster: intensity = signal, photon counts; reflectivity field 0-100 diffuse, 101-255
    /// retroreflective), vlp-16, vlp-32c, hdl-32e (Velodyne: intensity = calibrated
    /// reflectivity 0-100 diffuse, 101-255 retroreflective), pandar-xt32, pandar-qt64 (Hesai:
    /// intensity = reflectivity %, 0-255), avia, mid-360 (Livox non-repetitive scans,
    /// unorganised: intensity = reflectivity 0-150 diffuse, 151-255 retroreflective).
    #[arg(long, default_value = "os1-64")]
    pub sensor: String,
    /// LiDAR: measurements per rotation of an Ouster (512, 1024, 2048) [default: 1024]; the
    /// other sensors have their one mode at 10 Hz.
    #[arg(long)]
    pub columns: Option<usize>,
    /// LiDAR: rotation rate (10 or 20 Hz).
    #[arg(long, default_value_t = 10.0)]
    pub rate_hz: f64,
    /// LiDAR: spread the spinning sensor's beams uniformly over +-this many degrees [default:
    /// the sensor's table; the OS1-64's calibration, +21.02 to -21.41].
    #[arg(long)]
    pub half_fov_deg: Option<f64>,
    /// LiDAR: ground albedo at 865 nm (0..=1).
    #[arg(long, default_value_t = 0.3)]
    pub ground_albedo: f64,
    /// LiDAR: ascii or binary (PCD and PLY; CSV is text).
    #[arg(long, default_value = "binary")]
    pub encoding: String,
    /// Offset of the design's origin along the camera's x (metres, right; lidar: the camera's
    /// x of a camera mounted with the sensor, its right, the sensor's −y).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub x: f64,
    /// Offset of the design's origin along the camera's y (metres, down; lidar: the mounted
    /// camera's y, the sensor's −z).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub y: f64,
    /// Turn about the design's y axis (up as printed; degrees).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub yaw: f64,
    /// Tilt about the design's x axis (right as printed; degrees).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub tilt: f64,
    /// Roll about the design's z axis (out of its face; degrees).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub roll: f64,
    /// A TOML scene (the visual or thermal scene's fields, kebab-case) to start from.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Gaussian blur sigma (px).
    #[arg(long)]
    pub blur: Option<f64>,
    /// Noise sigma (gray levels; NETD in kelvin for thermal).
    #[arg(long)]
    pub noise: Option<f64>,
    /// Illumination level (visual; 1 = normal, 0.2 = dark).
    #[arg(long)]
    pub illumination: Option<f64>,
    /// Random background shapes (visual).
    #[arg(long)]
    pub clutter: Option<u32>,
    /// Seed of the noise and clutter.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output PNG (lidar: .pcd, .ply or .csv); the ground truth goes beside it as
    /// <name>.truth.json.
    #[arg(long)]
    pub out: PathBuf,
}

/// `artuga render`.
pub fn run(args: RenderArgs) -> Result<(), Failure> {
    use artuga::designs::manifest::ManifestDesign;
    use artuga::model::target::Target;
    use artuga::simulation::render::{KitTarget, Renderer, thermal::ThermalScene};
    let modality = args.which.clone().unwrap_or_else(|| args.modality.clone());
    let thermal = match modality.as_str() {
        "visual" => false,
        "thermal" => true,
        "lidar" => false,
        other => {
            return Err(Error::invalid(
                "modality",
                format!("'{other}' is not a modality; allowed: visual, thermal, lidar"),
            )
            .into());
        }
    };
    let (kit, params) = match subject(&args)? {
        ManifestDesign::Marker(p) => (false, p),
        ManifestDesign::Artuga(p) => (true, p),
        ManifestDesign::Board(_) | ManifestDesign::Array(_) if modality == "lidar" => {
            return Err(Error::invalid(
                "modality",
                "render lidar renders a marker or the ArTuga kit (--kind marker, artuga); a board renders in visual and thermal, the array in visual",
            )
            .into());
        }
        ManifestDesign::Board(board) => return render_board(&args, board, thermal),
        ManifestDesign::Array(_) if thermal => {
            return Err(Error::invalid(
                "modality",
                "'thermal' for the array (it is not heated); allowed: visual",
            )
            .into());
        }
        ManifestDesign::Array(spec) => return render_array(&args, &spec),
    };
    if modality == "lidar" {
        return render_lidar(&args, kit, &params);
    }
    let camera = camera_of(&args, thermal)?;
    let pose = pose_of(&args)?;
    let renderer = Renderer::new(camera).map_err(Failure::render("camera"))?;
    let target: Box<dyn Target> = if kit {
        Box::new(KitTarget::new(&artuga::designs::artuga::Kit::new(&params)?))
    } else {
        Box::new(params.marker()?)
    };
    let (png, truth) = if thermal {
        let mut scene = match (&args.scene, kit) {
            (Some(path), _) => {
                let path = path.display().to_string();
                config::parse::<ThermalScene>(&path, &config::read(&path)?)?
            }
            // The kit's own stack and ambient (from its manifest, or the defaults).
            (None, true) => ThermalScene::for_stack(
                &artuga::designs::artuga::Stack::new(&params)?,
                params.ambient_temperature,
            ),
            (None, false) => ThermalScene::default(),
        };
        if let Some(b) = args.blur {
            scene.blur_sigma_px = b;
        }
        if let Some(n) = args.noise {
            scene.netd_k = n;
        }
        let (image, truth) = renderer
            .thermal(target.as_ref(), &pose, &scene, args.seed)
            .map_err(Failure::render("scene"))?;
        (image.to_png(), truth)
    } else {
        let (image, truth) = renderer
            .visual(target.as_ref(), &pose, &visual_scene(&args)?, args.seed)
            .map_err(Failure::render("scene"))?;
        (image.to_png(), truth)
    };
    write_render(&args, &png, &truth.to_json())
}

/// `artuga render lidar`: an OS1-64 scan of the design resting on the ground (tilted: propped
/// on its lowest corner), the sensor looking down at it from `--distance` along its forward
/// axis (the TriOPS mount), written as a cloud file with the truth beside it.
fn render_lidar(
    args: &RenderArgs,
    kit: bool,
    params: &artuga::designs::artuga::ArtugaParams,
) -> Result<(), Failure> {
    use artuga::formats::cloud::Encoding;
    use artuga::model::target::Target;
    use artuga::simulation::render::KitTarget;
    use artuga::simulation::render::lidar::{ScanPattern, scan_resting};
    use artuga::simulation::render::lidar_sensors;
    if !(args.distance.is_finite() && args.distance > 0.0 && args.distance <= 200.0) {
        return Err(Error::invalid(
            "distance",
            format!("{} m; allowed: above 0 and at most 200 m", args.distance),
        )
        .into());
    }
    let encoding = match args.encoding.as_str() {
        "ascii" => Encoding::Ascii,
        "binary" => Encoding::Binary,
        other => {
            return Err(
                Error::invalid("encoding", format!("'{other}'; allowed: ascii, binary")).into(),
            );
        }
    };
    // The format is checked before any work (and again by the writer).
    artuga::formats::cloud::CloudFormat::of_path(&args.out)?;
    let mut model =
        lidar_sensors::sensor(&args.sensor, args.columns.unwrap_or(1024)).ok_or_else(|| {
            Error::invalid(
                "sensor",
                format!("'{}'; allowed: {}", args.sensor, lidar_sensors::NAMES_LINE),
            )
        })?;
    model.rate_hz = args.rate_hz;
    let spinning = model.pattern == ScanPattern::Spinning;
    if let Some(c) = args.columns
        && model.intensity != artuga::simulation::render::lidar::IntensityScale::OusterSignal
    {
        return Err(Error::invalid(
            "columns",
            format!(
                "{c}; allowed: only with an Ouster (--sensor os0-*, os1-*, os2-*); {} has one mode",
                model.name
            ),
        )
        .into());
    }
    if !spinning && args.half_fov_deg.is_some() {
        return Err(Error::invalid(
            "half-fov-deg",
            format!(
                "is for spinning sensors; allowed: not with --sensor {}",
                args.sensor
            ),
        )
        .into());
    }
    if let Some(h) = args.half_fov_deg {
        if !(h.is_finite() && h > 0.0 && h <= 90.0) {
            return Err(Error::invalid(
                "half-fov-deg",
                format!("{h}; allowed: above 0 and at most 90 degrees"),
            )
            .into());
        }
        model = model.with_uniform_fov(h);
    }
    let (target, half_m, depth_m): (Box<dyn Target>, [f64; 2], f64) = if kit {
        let kit = artuga::designs::artuga::Kit::new(params)?;
        let bed = [kit.stack.bed_mm.0 / 2000.0, kit.stack.bed_mm.1 / 2000.0];
        (
            Box::new(KitTarget::new(&kit)),
            bed,
            artuga::simulation::render::lidar::KIT_FACE_HEIGHT_M,
        )
    } else {
        let m = params.marker()?;
        let h = m.extent_mm() / 2000.0;
        (Box::new(m), [h, h], 0.001)
    };
    // One convention for every render (`pose_of`): the design's pose in the frame of a camera
    // mounted with the sensor, looking where it looks, so the same flags put the design at the
    // same place before a camera and before the LiDAR of one rig. The design rests on the
    // ground at its lowest corner (a tilted kit is propped on its low edge), and the sensor
    // hangs above it (`scan_resting`).
    let (frame, pose) = scan_resting(
        &model,
        target.as_ref(),
        (half_m, depth_m),
        &pose_of(args)?.0,
        args.ground_albedo,
        args.seed,
    )
    .map_err(Failure::render("scene"))?;
    let mut truth = frame.truth.to_json();
    truth["sensor"] = serde_json::json!({
        "model": model.name,
        "columns": model.grid().1,
        "rows": model.grid().0,
        "intensity": match model.intensity {
            artuga::simulation::render::lidar::IntensityScale::OusterSignal => "Ouster signal (photon counts); reflectivity field: 0-100 diffuse, 101-255 retroreflective".to_string(),
            artuga::simulation::render::lidar::IntensityScale::Reflectivity { diffuse_max } => format!("calibrated reflectivity: 0-{diffuse_max} diffuse, above retroreflective, at most 255"),
        },
        "rate_hz": model.rate_hz,
        "frame": if spinning {
            "sensor frame (x forward, y left, z up), metres; organised rows = beams, top first"
        } else {
            "sensor frame (x forward, y left, z up), metres; unorganised, returns only"
        },
        "world_from_sensor": matrix_rows(&pose),
    });
    let truth_path = args.out.with_extension("truth.json");
    let bytes = artuga::formats::cloud::to_bytes(
        &frame.cloud,
        artuga::formats::cloud::CloudFormat::of_path(&args.out)?,
        encoding,
    )?;
    let mut truth_bytes = serde_json::to_vec_pretty(&truth).expect("JSON");
    truth_bytes.push(b'\n');
    artuga::output::write_atomic(&args.out, &bytes)?;
    artuga::output::write_atomic(&truth_path, &truth_bytes)?;
    println!(
        "wrote {} ({} returns of {}) and {}",
        args.out.display(),
        frame.cloud.returns().count(),
        frame.cloud.points.len(),
        truth_path.display()
    );
    Ok(())
}

/// The design to render: `--design`'s manifest entry of `--kind` (or its first), or without a
/// manifest the default design of `--kind` (`--kit`: artuga; the marker takes --dict, --id and
/// --size).
fn subject(args: &RenderArgs) -> Result<artuga::designs::manifest::ManifestDesign, Error> {
    use artuga::designs::manifest::{KINDS, ManifestDesign, read};
    let kind = args
        .kind
        .clone()
        .or_else(|| args.kit.then(|| "artuga".to_string()));
    if let Some(path) = &args.design {
        return read(
            &path.display().to_string(),
            &read_text(path)?,
            kind.as_deref(),
        );
    }
    let params = || artuga::designs::artuga::ArtugaParams {
        dict: args.dict.clone().unwrap_or_else(|| "4x4_50".into()),
        id: args.id.unwrap_or(0),
        size: args.size.clone().unwrap_or_else(|| "220mm".into()),
        ..Default::default()
    };
    Ok(match kind.as_deref().unwrap_or("marker") {
        "marker" => ManifestDesign::Marker(params()),
        "artuga" => ManifestDesign::Artuga(params()),
        "board" => {
            ManifestDesign::Board(artuga::designs::board::make::BoardParams::default().board()?)
        }
        "array" => ManifestDesign::Array(artuga::designs::array::ArraySpec::default()),
        other => {
            return Err(Error::invalid(
                "kind",
                format!("'{other}'; allowed: {}", KINDS.join(", ")),
            ));
        }
    })
}

/// The camera of `--camera`, or the preset of the modality.
fn camera_of(args: &RenderArgs, thermal: bool) -> Result<artuga::model::camera::Camera, Error> {
    use artuga::model::camera::Camera;
    Ok(match &args.camera {
        Some(path) => read_camera("camera", path)?,
        None if thermal => Camera::thermal_preset(),
        None => Camera::visual_preset(),
    })
}

/// The pose of the flags: the design's frame facing the camera, its origin at (--x, --y,
/// --distance) in the camera frame, turned about its own axes.
fn pose_of(args: &RenderArgs) -> Result<artuga::model::camera::CameraFromTarget, Error> {
    use artuga::model::camera::CameraFromTarget;
    if !(args.distance.is_finite() && args.distance > 0.0) {
        return Err(Error::invalid(
            "distance",
            format!("{} m must be a positive distance in metres", args.distance),
        ));
    }
    Ok(
        CameraFromTarget::frontal(args.x, args.y, args.distance).rotated_in_target(
            nalgebra::UnitQuaternion::from_euler_angles(
                args.tilt.to_radians(),
                args.yaw.to_radians(),
                args.roll.to_radians(),
            ),
        ),
    )
}

/// The visual scene of `--scene` and the flags.
fn visual_scene(args: &RenderArgs) -> Result<artuga::simulation::render::VisualScene, Error> {
    use artuga::simulation::render::visual::VisualScene;
    let mut scene = match &args.scene {
        Some(path) => {
            let path = path.display().to_string();
            config::parse::<VisualScene>(&path, &config::read(&path)?)?
        }
        None => VisualScene::default(),
    };
    overlay(&mut scene.blur_sigma_px, &args.blur);
    overlay(&mut scene.noise_sigma, &args.noise);
    overlay(&mut scene.illumination, &args.illumination);
    overlay(&mut scene.clutter, &args.clutter);
    Ok(scene)
}

/// Writes the image and its truth (`<out>.truth.json`) and says so.
fn write_render(args: &RenderArgs, png: &[u8], truth: &serde_json::Value) -> Result<(), Failure> {
    let truth_path = args.out.with_extension("truth.json");
    let mut truth_json = serde_json::to_vec_pretty(truth).expect("JSON");
    truth_json.push(b'\n');
    artuga::output::write_atomic(&args.out, png)?;
    artuga::output::write_atomic(&truth_path, &truth_json)?;
    println!("wrote {} and {}", args.out.display(), truth_path.display());
    Ok(())
}

/// The circle board, printed (visual) or as built (thermal: its heated-bed kit, white-hot);
/// the truth adds the circle centres in pixels, OpenCV's order.
fn render_board(
    args: &RenderArgs,
    board: artuga::designs::board::CircleBoard,
    thermal: bool,
) -> Result<(), Failure> {
    use artuga::designs::board::BoardTarget;
    use artuga::simulation::render::{Renderer, thermal::ThermalScene};
    let camera = camera_of(args, thermal)?;
    let pose = pose_of(args)?;
    let renderer = Renderer::new(camera).map_err(Failure::render("camera"))?;
    let target = BoardTarget {
        board,
        as_built: thermal,
    };
    let (png, truth) = if thermal {
        let mut scene = match &args.scene {
            Some(path) => {
                let path = path.display().to_string();
                config::parse::<ThermalScene>(&path, &config::read(&path)?)?
            }
            None => ThermalScene::default(),
        };
        if let Some(b) = args.blur {
            scene.blur_sigma_px = b;
        }
        if let Some(n) = args.noise {
            scene.netd_k = n;
        }
        let (image, truth) = renderer
            .thermal(&target, &pose, &scene, args.seed)
            .map_err(Failure::render("scene"))?;
        (image.to_png(), truth)
    } else {
        let (image, truth) = renderer
            .visual(&target, &pose, &visual_scene(args)?, args.seed)
            .map_err(Failure::render("scene"))?;
        (image.to_png(), truth)
    };
    let centres: Vec<Option<[f64; 2]>> = target
        .centres_m()
        .iter()
        .map(|c| camera.project(&pose.transform_point(c)).map(|p| [p.x, p.y]))
        .collect();
    let mut truth = truth.to_json();
    truth["centres_px"] = serde_json::json!(centres);
    write_render(args, &png, &truth)
}

/// The spatial array in visual light, seen from the pose of the flags (its g frame placed as
/// a design's frame); the truth gives M_{c,g} and each marker's corners.
fn render_array(
    args: &RenderArgs,
    spec: &artuga::designs::array::ArraySpec,
) -> Result<(), Failure> {
    use artuga::simulation::render::Renderer;
    let array = artuga::designs::array::MarkerArray::new(spec)?;
    let camera = camera_of(args, false)?;
    let pose = pose_of(args)?;
    let renderer = Renderer::new(camera).map_err(Failure::render("camera"))?;
    let planes = array.placed(&pose.0, &|_, _| 1.0);
    let (image, truths) = renderer
        .visual_planes(&planes, &visual_scene(args)?, args.seed)
        .map_err(Failure::render("scene"))?;
    let truth = serde_json::json!({
        "frame": "g: the array's frame (footprint centre on the ground, z up); metres",
        "camera_from_array": matrix_rows(&pose.0),
        "markers": truths.iter().map(|t| t.to_json()).collect::<Vec<_>>(),
    });
    write_render(args, &image.to_png(), &truth)
}
