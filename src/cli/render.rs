//! `artuga render`: synthetic visual, thermal and LiDAR data of a design, with its truth.

use super::Failure;
use super::inputs::overlay;
use super::inputs::{read_camera, read_text};
use artuga::designs::template as config;
use artuga::error::Error;
use artuga::model::transform::matrix_rows;
use clap::Args;
use nalgebra::Isometry3;
use std::path::{Path, PathBuf};

/// `artuga render [MODALITY] (--design MANIFEST [--kind K] | --kind K | --dict D --id N --size S
/// [--kit]) --distance M [pose] --out IMG`.
///
/// One convention for every design and modality (DESIGN.md's frames): the design's own frame
/// (a marker's or board's: centre origin, x right, y up as printed, z out of the face; the
/// array's g: footprint centre on the ground, z up) is placed facing the camera, its origin at
/// (--x, --y, --distance) in the camera frame (OpenCV's: x right, y down, z forward), then
/// turned about its own axes: --tilt about x, --yaw about y, --roll about z. LiDAR scans keep
/// the design lying on the ground and place the sensor so that this holds in the frame of a
/// camera mounted with it.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// visual, thermal or lidar (the same as --modality; `artuga render lidar …`).
    #[arg(value_name = "MODALITY")]
    pub which: Option<String>,
    /// A `manifest.json` written by `artuga make`; --kind picks which of its designs.
    #[arg(long)]
    pub design: Option<PathBuf>,
    /// marker, artuga (the fabrication kit), board (printed in visual; as built, on its heated
    /// bed, in thermal and lidar) or array (visual and lidar; it is not heated, so no thermal):
    /// the design of --design's manifest to render, or without --design the default design of
    /// that kind [default: the manifest's first; marker].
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
    /// sensor's forward axis; unturned, the sensor looks straight down from this height above
    /// the design's origin: a marker's, kit's or board's face, the array's footprint centre).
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
    /// LiDAR: ascii or binary, for PCD and PLY [default: binary; CSV is always ascii].
    #[arg(long)]
    pub encoding: Option<String>,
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
    /// Thermal, a kit: sunlight on it (W/m2, 0..=1400), absorbed by each face's paint, tape or
    /// bare metal, and warming the ground around it (the heat model's outdoors conditions, as
    /// the error budget's outdoors term) [default: 0, a lab].
    #[arg(long, value_name = "W_M2")]
    pub sun: Option<f64>,
    /// Thermal, a kit: wind over it (m/s, 0..=40), cooling its faces [default: 0, still air].
    #[arg(long, value_name = "M_S")]
    pub wind: Option<f64>,
    /// Seed of the noise and clutter.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output PNG (lidar: .pcd, .ply or .csv); the ground truth goes beside it as
    /// <name>.truth.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite --out even when it is not an earlier render (one without its .truth.json).
    #[arg(long)]
    pub force: bool,
}

/// Refuses an `--out` that holds something other than an earlier render: a folder, or a file
/// without the `<name>.truth.json` every render writes beside its output (a photo, say),
/// unless `--force`. An earlier render is replaced, so a rerun works.
fn check_out(out: &Path, force: bool) -> Result<(), Error> {
    if out.is_dir() {
        return Err(Error::invalid(
            "out",
            format!("{} is a folder; name the file to write", out.display()),
        ));
    }
    let truth = out.with_extension("truth.json");
    if !force && std::fs::symlink_metadata(out).is_ok() && !truth.exists() {
        return Err(Error::invalid(
            "out",
            format!(
                "{} exists and is not an earlier render (no {} beside it); choose another name, or pass --force to overwrite it",
                out.display(),
                truth.display()
            ),
        ));
    }
    Ok(())
}

/// `artuga render`.
pub fn run(args: RenderArgs) -> Result<(), Failure> {
    use artuga::designs::manifest::ManifestDesign;
    use artuga::model::target::Target;
    use artuga::simulation::render::{KitTarget, Renderer, thermal::ThermalScene};
    check_out(&args.out, args.force)?;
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
    refuse_flags_of_other_modalities(&args, &modality)?;
    if modality != "lidar" && !has_extension(&args.out, "png") {
        return Err(Error::invalid(
            "out",
            format!(
                "'{}': render {modality} writes a PNG; allowed: a .png path (a point cloud .pcd, .ply or .csv is render lidar's)",
                args.out.display()
            ),
        )
        .into());
    }
    let design = subject(&args)?;
    if modality == "lidar" {
        return render_lidar(&args, &design);
    }
    let (kit, params) = match design {
        ManifestDesign::Marker(p) => (false, p),
        ManifestDesign::Artuga(p) => (true, p),
        ManifestDesign::Board(board) => return render_board(&args, board, thermal),
        ManifestDesign::GridBoard(params) => return render_grid_board(&args, &params, thermal),
        ManifestDesign::Array(_) if thermal => {
            return Err(Error::invalid(
                "modality",
                "'thermal' for the array: it is not heated, so a thermal camera sees no code on it; allowed: visual, lidar",
            )
            .into());
        }
        ManifestDesign::Array(spec) => return render_array(&args, &spec),
    };
    let camera = camera_of(&args, thermal)?;
    let pose = pose_of(&args)?;
    let renderer = Renderer::new(camera).map_err(Failure::render("camera"))?;
    let target: Box<dyn Target> = if kit {
        Box::new(KitTarget::new(&artuga::designs::artuga::Kit::new(&params)?))
    } else {
        Box::new(params.marker()?)
    };
    let (png, truth) = if thermal {
        if (args.sun.is_some() || args.wind.is_some()) && (!kit || args.scene.is_some()) {
            return Err(Error::invalid(
                if args.sun.is_some() { "sun" } else { "wind" },
                "applies to a kit's thermal render without --scene (a scene file sets the temperatures itself; a printed marker has no heated bed); allowed: --kit or an artuga design",
            )
            .into());
        }
        let mut scene = match (&args.scene, kit) {
            (Some(path), _) => {
                let path = path.display().to_string();
                config::parse::<ThermalScene>(&path, &config::read(&path)?)?
            }
            // The kit's own stack and ambient (from its manifest, or the defaults), in the sun
            // and wind asked for.
            (None, true) => ThermalScene::for_stack_in(
                &artuga::designs::artuga::Stack::new(&params)?,
                params.ambient_temperature,
                &outdoors(&args)?,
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

/// The heat model's conditions of `--sun` and `--wind` (still air and no sun without them).
fn outdoors(args: &RenderArgs) -> Result<artuga::model::heat::Conditions, Error> {
    let check = |field: &'static str, v: Option<f64>, max: f64, unit: &str| match v {
        Some(v) if !(v.is_finite() && (0.0..=max).contains(&v)) => Err(Error::invalid(
            field,
            format!("{v}; allowed: 0..={max} {unit}"),
        )),
        v => Ok(v.unwrap_or(0.0)),
    };
    Ok(artuga::model::heat::Conditions {
        sun_w_m2: check("sun", args.sun, 1400.0, "W/m2")?,
        wind_m_s: check("wind", args.wind, 40.0, "m/s")?,
        ..artuga::model::heat::Conditions::still()
    })
}

/// Height (m) of a printed marker's face above the ground when its sheet lies there.
const PRINTED_FACE_HEIGHT_M: f64 = 0.001;

/// `artuga render lidar`: a scan by `--sensor` (default OS1-64) of the design lying on the ground as built (a printed
/// marker on its sheet, the kit and the board on their heated beds, the array standing on its
/// footprint), written as a cloud file with the truth beside it. The sensor is placed so that
/// the design has the pose of the flags in the frame of a camera mounted with the sensor and
/// looking where it looks (`pose_of`: the one convention of every render): with no turn it looks
/// straight down (the TriOPS mount) from --distance above the design's origin (a marker's,
/// kit's or board's face; the array's footprint centre on the ground); a turn tilts the sensor,
/// never the design into the ground.
fn render_lidar(
    args: &RenderArgs,
    design: &artuga::designs::manifest::ManifestDesign,
) -> Result<(), Failure> {
    use artuga::designs::board::BoardTarget;
    use artuga::designs::manifest::ManifestDesign;
    use artuga::formats::cloud::Encoding;
    use artuga::model::camera::CameraFromTarget;
    use artuga::simulation::render::KitTarget;
    use artuga::simulation::render::lidar::{
        KIT_FACE_HEIGHT_M, LidarScene, LidarTarget, ScanPattern, array_scene, looking_down,
        simulate,
    };
    use artuga::simulation::render::lidar_sensors;
    use nalgebra::{Point3, Translation3, UnitQuaternion};
    if !(args.distance.is_finite() && args.distance > 0.0 && args.distance <= 200.0) {
        return Err(Error::invalid(
            "distance",
            format!("{} m; allowed: above 0 and at most 200 m", args.distance),
        )
        .into());
    }
    // The format is checked before any work (and again by the writer).
    let format = artuga::formats::cloud::CloudFormat::of_path(&args.out)?;
    let csv = format == artuga::formats::cloud::CloudFormat::Csv;
    let encoding = match args.encoding.as_deref() {
        None if csv => Encoding::Ascii,
        None | Some("binary") => Encoding::Binary,
        Some("ascii") => Encoding::Ascii,
        Some(other) => {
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
    // The design's frame origin above the ground (m).
    let origin_height_m = match design {
        ManifestDesign::Marker(_) => PRINTED_FACE_HEIGHT_M,
        ManifestDesign::Artuga(_) | ManifestDesign::Board(_) | ManifestDesign::GridBoard(_) => {
            KIT_FACE_HEIGHT_M
        }
        ManifestDesign::Array(_) => 0.0,
    };
    // A camera mounted with the sensor, looking where it looks: camera z = the sensor's forward
    // x, camera x = its −y, camera y = its −z.
    let sensor_from_camera = Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_matrix(&nalgebra::Matrix3::new(
            0.0, 0.0, 1.0, //
            -1.0, 0.0, 0.0, //
            0.0, -1.0, 0.0,
        )),
    );
    // The design lies on the ground where the sensor looking straight down from --distance
    // above it sees it untouched; the flags' pose then places the sensor.
    let world_from_design = looking_down(0.0, 0.0, origin_height_m + args.distance)
        * sensor_from_camera
        * CameraFromTarget::frontal(0.0, 0.0, args.distance).0;
    let camera_from_design = pose_of(args)?.0;
    let world_from_sensor =
        world_from_design * camera_from_design.inverse() * sensor_from_camera.inverse();
    let height = world_from_sensor.translation.z;
    if height <= origin_height_m {
        return Err(Error::invalid(
            "tilt",
            format!(
                "--tilt {} --yaw {} would put the sensor {:.3} m below the design's face; allowed: a turn that keeps the sensor above the design (tilt and yaw within 90 deg together)",
                args.tilt,
                args.yaw,
                origin_height_m - height
            ),
        )
        .into());
    }
    let sensor_from_design = world_from_sensor.inverse() * world_from_design;
    fn slab<'a>(
        target: &'a dyn artuga::model::target::Target,
        world_from_target: Isometry3<f64>,
        half_extent_m: [f64; 2],
        depth_m: f64,
    ) -> LidarScene<'a> {
        LidarScene {
            targets: vec![LidarTarget {
                target,
                world_from_target,
                half_extent_m,
                depth_m,
                slab_albedo: 0.1,
                white_is_retroreflective: false,
            }],
            occluders: vec![],
            ground_albedo: None,
        }
    }
    // The owned designs the scene borrows.
    let (kit, marker, board, array);
    let mut centres = None;
    let (mut scene, what) = match design {
        ManifestDesign::Artuga(params) => {
            let built = artuga::designs::artuga::Kit::new(params)?;
            let bed = [built.stack.bed_mm.0 / 2000.0, built.stack.bed_mm.1 / 2000.0];
            kit = KitTarget::new(&built);
            (
                slab(&kit, world_from_design, bed, KIT_FACE_HEIGHT_M),
                "the ArTuga kit on its heated bed",
            )
        }
        ManifestDesign::GridBoard(params) => {
            let built = params.grid_kit()?;
            let bed = [built.stack.bed_mm.0 / 2000.0, built.stack.bed_mm.1 / 2000.0];
            kit = KitTarget::new(&built);
            (
                slab(&kit, world_from_design, bed, KIT_FACE_HEIGHT_M),
                if built.stack.tape {
                    "the grid board's kit on its heated bed (taped aluminium, black cork)"
                } else {
                    "the grid board's kit on its heated bed (white-painted aluminium, black cork; no retroreflective tape)"
                },
            )
        }
        ManifestDesign::Marker(params) => {
            marker = params.marker()?;
            let h = marker.extent_mm() / 2000.0;
            (
                slab(&marker, world_from_design, [h, h], PRINTED_FACE_HEIGHT_M),
                "a printed marker (paper and ink, no retroreflective film)",
            )
        }
        ManifestDesign::Board(b) => {
            let (w, h) = b.extent_mm();
            board = BoardTarget {
                board: b.clone(),
                as_built: true,
            };
            centres = Some(
                board
                    .centres_m()
                    .iter()
                    .map(|c| {
                        let p = sensor_from_design * Point3::new(c.x, c.y, c.z);
                        [p.x, p.y, p.z]
                    })
                    .collect::<Vec<[f64; 3]>>(),
            );
            (
                slab(
                    &board,
                    world_from_design,
                    [w / 2000.0, h / 2000.0],
                    KIT_FACE_HEIGHT_M,
                ),
                "the circle board as built (black aluminium discs in white cork) on its heated bed",
            )
        }
        ManifestDesign::Array(spec) => {
            array = artuga::designs::array::MarkerArray::new(spec)?;
            let scene = array_scene(&array, &world_from_design).ok_or_else(|| {
                Error::invalid(
                    "array",
                    "its body mesh could not be built for the LiDAR; allowed: a design `make array` accepts",
                )
            })?;
            (
                scene,
                "the spatial array standing on its footprint (white retroreflective film)",
            )
        }
    };
    scene.ground_albedo = Some(args.ground_albedo);
    let frame = simulate(&model, &scene, &world_from_sensor, args.seed)
        .map_err(Failure::render("scene"))?;
    let mut truth = frame.truth.to_json();
    truth["design"] = serde_json::json!(what);
    truth["sensor_from_design"] = serde_json::json!(matrix_rows(&sensor_from_design));
    if let Some(centres) = centres {
        truth["centres"] = serde_json::json!(centres);
    }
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
        "world_from_sensor": matrix_rows(&world_from_sensor),
    });
    let truth_path = args.out.with_extension("truth.json");
    let bytes = artuga::formats::cloud::to_bytes(&frame.cloud, format, encoding)?;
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

/// Whether `path` ends in `.ext` (any case).
fn has_extension(path: &std::path::Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// A flag of another modality is refused rather than ignored (e.g. `--camera` for a LiDAR
/// scan, which has no camera).
fn refuse_flags_of_other_modalities(args: &RenderArgs, modality: &str) -> Result<(), Error> {
    let camera_flags = [
        ("camera", args.camera.is_some()),
        ("scene", args.scene.is_some()),
        ("blur", args.blur.is_some()),
        ("noise", args.noise.is_some()),
    ];
    let lidar_flags = [("encoding", args.encoding.is_some())];
    let visual_flags = [
        ("illumination", args.illumination.is_some()),
        ("clutter", args.clutter.is_some()),
    ];
    let refused = match modality {
        "lidar" => camera_flags
            .iter()
            .chain(&visual_flags)
            .find(|(_, given)| *given)
            .map(|(flag, _)| (*flag, "visual and thermal renders (render lidar simulates an Ouster OS1-64: --columns, --rate-hz, --half-fov-deg, --ground-albedo)")),
        "thermal" => visual_flags
            .iter()
            .find(|(_, given)| *given)
            .map(|(flag, _)| (*flag, "visual renders (thermal: --blur, --noise as NETD, --scene)"))
            .or_else(|| lidar_flags.iter().find(|(_, given)| *given).map(|(flag, _)| (*flag, "render lidar's cloud files"))),
        _ => lidar_flags
            .iter()
            .find(|(_, given)| *given)
            .map(|(flag, _)| (*flag, "render lidar's cloud files")),
    };
    let heat_flags = [("sun", args.sun.is_some()), ("wind", args.wind.is_some())];
    let refused = refused.or_else(|| {
        (modality != "thermal")
            .then(|| heat_flags.iter().find(|(_, given)| *given))
            .flatten()
            .map(|(flag, _)| {
                (
                    *flag,
                    "thermal renders of a kit (the heat model's outdoors conditions)",
                )
            })
    });
    match refused {
        Some((flag, allowed)) => Err(Error::invalid(
            flag,
            format!("does not apply to render {modality}; it is for {allowed}"),
        )),
        None => Ok(()),
    }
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

/// A grid board (checkerboard, AprilGrid, ChArUco), printed (visual) or as built (thermal: its heated
/// kit, white-hot, with the kit's stack and ambient); the truth adds the board's points in
/// pixels, in `board.json`'s order.
fn render_grid_board(
    args: &RenderArgs,
    params: &artuga::designs::board::make::BoardParams,
    thermal: bool,
) -> Result<(), Failure> {
    use artuga::designs::board::{
        aprilgrid::AprilGridTarget, charuco::CharucoTarget, checker::CheckerTarget,
    };
    use artuga::model::target::Target;
    use artuga::simulation::render::KitTarget;
    use artuga::simulation::render::{Renderer, thermal::ThermalScene};
    let camera = camera_of(args, thermal)?;
    let pose = pose_of(args)?;
    let renderer = Renderer::new(camera).map_err(Failure::render("camera"))?;
    let (printed, points): (Box<dyn Target>, Vec<nalgebra::Point3<f64>>) =
        match params.pattern.as_str() {
            "checkerboard" => {
                let board = params.checkerboard()?;
                let points = board.corners_target_m();
                (Box::new(CheckerTarget { board }), points)
            }
            "charuco" => {
                let board = params.charuco()?;
                let points = board.corners_target_m();
                (Box::new(CharucoTarget::new(board)), points)
            }
            _ => {
                let board = params.aprilgrid()?;
                let points = board.points_target_m();
                (Box::new(AprilGridTarget::new(board)), points)
            }
        };
    let (png, truth) = if thermal {
        let kit = params.grid_kit()?;
        let mut scene = match &args.scene {
            Some(path) => {
                let path = path.display().to_string();
                config::parse::<ThermalScene>(&path, &config::read(&path)?)?
            }
            None => ThermalScene::for_stack(&kit.stack, kit.stack.ambient_c),
        };
        if let Some(b) = args.blur {
            scene.blur_sigma_px = b;
        }
        if let Some(n) = args.noise {
            scene.netd_k = n;
        }
        let (image, truth) = renderer
            .thermal(&KitTarget::new(&kit), &pose, &scene, args.seed)
            .map_err(Failure::render("scene"))?;
        (image.to_png(), truth)
    } else {
        let (image, truth) = renderer
            .visual(printed.as_ref(), &pose, &visual_scene(args)?, args.seed)
            .map_err(Failure::render("scene"))?;
        (image.to_png(), truth)
    };
    let points_px: Vec<Option<[f64; 2]>> = points
        .iter()
        .map(|c| camera.project(&pose.transform_point(c)).map(|p| [p.x, p.y]))
        .collect();
    let mut truth = truth.to_json();
    truth["points_px"] = serde_json::json!(points_px);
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
