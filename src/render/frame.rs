//! One frame's parameters: the camera placed in the planet's frame, the sun, the effects and
//! the tone mapping, and their GPU mirror `FrameGpu` (WGSL `Frame`, shaders/common/frame.wgsl).
//! Positions in kilometres from the planet's centre; the camera stands above the point (0, 0, R)
//! of the ground, where the terrain is centred; x, y horizontal there, z up.

use crate::clouds::CloudLayerGpu;
use crate::fog::{FogLayerGpu, FogMedium};
use crate::reference::geometry::direction_from_angles;
use crate::scene::FogMethod;
use crate::scene::{AerialPerspectiveMethod, Scene, Tonemap};
use crate::terrain::{self, TerrainParamsGpu};
use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec3};

/// A camera lower than this above the surface under it (terrain or ground) is lifted to it, so
/// a camera below the ground sees what one standing on it sees.
pub const MIN_CAMERA_HEIGHT_M: f64 = 1.0;

/// Albedo of the terrain's low, murky material and of its high, light one (the seed's two).
pub const LOW_ALBEDO: [f32; 4] = [0.045, 0.055, 0.03, 0.0];
/// See [`LOW_ALBEDO`].
pub const HIGH_ALBEDO: [f32; 4] = [0.32, 0.3, 0.27, 0.0];

// Bits of `FrameGpu::flags` (WGSL `FLAG_*`, shaders/common/frame.wgsl): what a frame draws.
/// The sky (scattered light along view rays that leave the atmosphere).
pub const FLAG_SKY: u32 = 1;
/// The sun's disc.
pub const FLAG_SUN_DISC: u32 = 2;
/// Limb darkening of the disc.
pub const FLAG_LIMB_DARKENING: u32 = 4;
/// The terrain's height field.
pub const FLAG_TERRAIN: u32 = 8;
/// The air between the camera and a surface (aerial perspective).
pub const FLAG_AERIAL_PERSPECTIVE: u32 = 16;
/// The terrain's shadows of the sun.
pub const FLAG_SHADOWS: u32 = 32;
/// A marker where the sun is.
pub const FLAG_SUN_MARKER: u32 = 64;
/// A grid over the ground.
pub const FLAG_GRID: u32 = 128;
/// Dither after tone mapping.
pub const FLAG_DITHER: u32 = 256;
/// Light shafts: the terrain's shadow in the air.
pub const FLAG_LIGHT_SHAFTS: u32 = 512;
/// The cloud layer (its march, its shadow on the ground).
pub const FLAG_CLOUDS: u32 = 1024;
/// Height fog marched in the shading pass (`fog::FogMethod::LightPass`; fog in the tables needs
/// no flag).
pub const FLAG_FOG: u32 = 2048;
/// Aerial perspective from the frame's volume (`render.aerial_perspective = "volume"`; the
/// shading pass still marches per pixel for a camera in space).
pub const FLAG_AERIAL_VOLUME: u32 = 4096;

/// WGSL `Frame`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct FrameGpu {
    /// Camera position, km from the planet's centre.
    pub camera_km: [f32; 3],
    /// tan(vertical field of view / 2).
    pub tan_half_fov: f32,
    /// The camera's unit right vector.
    pub right: [f32; 3],
    /// Width over height.
    pub aspect: f32,
    /// The camera's unit up vector.
    pub up: [f32; 3],
    /// Multiplies radiance before tone mapping.
    pub exposure: f32,
    /// The camera's unit view direction (the image's centre).
    pub forward: [f32; 3],
    /// Angular radius of the sun's disc, radians.
    pub sun_angular_radius: f32,
    /// Unit direction toward the sun.
    pub sun_direction: [f32; 3],
    /// `FLAG_*` bits.
    pub flags: u32,
    /// Scattering coefficients of table A's constituents (as [`FrameSettings::to_gpu`] is
    /// given them): the Mie-in-alpha extrapolation reads their ratio to table B's, so the unit
    /// cancels.
    pub scattering_a: [f32; 4],
    /// The same for table B.
    pub scattering_b: [f32; 4],
    /// [`LOW_ALBEDO`].
    pub low_albedo: [f32; 4],
    /// [`HIGH_ALBEDO`].
    pub high_albedo: [f32; 4],
    /// Width, height, pixels.
    pub size: [u32; 2],
    /// The operator: 0 Hable, 1 ACES, 2 linear.
    pub tonemap: u32,
    /// Counts frames (the dither's seed).
    pub frame_index: u32,
    /// The fog the shading pass marches (zeros without `FLAG_FOG`).
    pub fog: FogLayerGpu,
}

/// The frame a scene describes, in f64, before it goes to the GPU.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameSettings {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Camera position, km from the planet's centre (already lifted above the surface).
    pub camera_km: DVec3,
    /// Unit view direction (the centre of the image) and sun direction.
    pub view: DVec3,
    /// Unit direction toward the sun.
    pub sun: DVec3,
    /// Vertical field of view, degrees.
    pub fov_deg: f64,
    /// Multiplies radiance before tone mapping.
    pub exposure: f64,
    /// The tone mapping operator.
    pub tonemap: Tonemap,
    /// `FLAG_*` bits.
    pub flags: u32,
    /// Angular radius of the sun's disc, radians.
    pub sun_angular_radius_rad: f64,
    /// Counts frames (the dither's seed).
    pub frame_index: u32,
    /// The cloud layer, when the scene has one (`FLAG_CLOUDS` set).
    pub clouds: Option<CloudLayerGpu>,
    /// The fog the shading pass marches, when the scene's fog is drawn there (`FLAG_FOG` set).
    pub fog: Option<FogLayerGpu>,
}

impl FrameSettings {
    /// The frame of `scene`; `terrain` is the terrain the camera stands on (None: no terrain).
    pub fn from_scene(scene: &Scene, terrain: Option<&TerrainParamsGpu>) -> FrameSettings {
        let effects = &scene.effects;
        let fog = match &scene.fog_plan {
            Some(plan) if plan.method == FogMethod::LightPass => {
                FogMedium::of(&scene.fog).map(|medium| medium.to_gpu(&scene.atmosphere))
            }
            _ => None,
        };
        let mut flags = 0;
        for (on, flag) in [
            (effects.sky, FLAG_SKY),
            (effects.sun_disc, FLAG_SUN_DISC),
            (effects.limb_darkening, FLAG_LIMB_DARKENING),
            (effects.terrain && terrain.is_some(), FLAG_TERRAIN),
            (effects.aerial_perspective, FLAG_AERIAL_PERSPECTIVE),
            (effects.shadows && effects.terrain, FLAG_SHADOWS),
            (effects.light_shafts && effects.terrain, FLAG_LIGHT_SHAFTS),
            (scene.sun.marker, FLAG_SUN_MARKER),
            (scene.terrain.grid, FLAG_GRID),
            (scene.render.dither, FLAG_DITHER),
            (scene.clouds.on(), FLAG_CLOUDS),
            (fog.is_some(), FLAG_FOG),
            (
                effects.aerial_perspective
                    && scene.render.aerial_perspective == AerialPerspectiveMethod::Volume,
                FLAG_AERIAL_VOLUME,
            ),
        ] {
            if on {
                flags |= flag;
            }
        }
        let bottom_km = crate::units::km_from_m(scene.atmosphere.bottom_radius_m);
        let surface_km = match terrain {
            Some(params) if flags & FLAG_TERRAIN != 0 => {
                terrain::surface_height_km(params, [0.0, 0.0]) as f64
            }
            _ => 0.0,
        };
        let height_km = crate::units::km_from_m(scene.camera.altitude_m.max(MIN_CAMERA_HEIGHT_M));
        FrameSettings {
            width: scene.render.width,
            height: scene.render.height,
            camera_km: DVec3::new(0.0, 0.0, bottom_km + surface_km + height_km),
            view: direction_from_angles(
                scene.camera.view_zenith_deg.to_radians(),
                scene.camera.view_azimuth_deg.to_radians(),
            ),
            sun: direction_from_angles(
                scene.sun.zenith_deg.to_radians(),
                scene.sun.azimuth_deg.to_radians(),
            ),
            fov_deg: scene.camera.fov_deg,
            exposure: scene.render.exposure,
            tonemap: scene.render.tonemap,
            flags,
            sun_angular_radius_rad: scene.atmosphere.sun_angular_radius_rad,
            frame_index: 0,
            clouds: scene
                .clouds
                .on()
                .then(|| CloudLayerGpu::new(&scene.clouds, scene.atmosphere.bottom_radius_m)),
            fog,
        }
    }

    /// Right, up and forward of the camera: forward the view, right horizontal.
    pub fn basis(&self) -> (DVec3, DVec3, DVec3) {
        let forward = self.view.normalize();
        let zenith = self.camera_km.normalize_or(DVec3::Z);
        let reference = if forward.cross(zenith).length() > 1e-6 {
            zenith
        } else {
            DVec3::X
        };
        let right = forward.cross(reference).normalize();
        (right, right.cross(forward), forward)
    }

    /// Unit direction through the centre of pixel (x, y), y down: the twin of the shaders'
    /// `pixel_direction`.
    pub fn pixel_direction(&self, x: u32, y: u32) -> DVec3 {
        let (right, up, forward) = self.basis();
        let tan_half_fov = (0.5 * self.fov_deg.to_radians()).tan();
        let aspect = self.width as f64 / self.height as f64;
        let ndc_x = (x as f64 + 0.5) / self.width as f64 * 2.0 - 1.0;
        let ndc_y = (y as f64 + 0.5) / self.height as f64 * 2.0 - 1.0;
        (forward + right * (ndc_x * tan_half_fov * aspect) - up * (ndc_y * tan_half_fov))
            .normalize()
    }

    /// The GPU form, with the scattering coefficients of tables A and B (per metre).
    pub fn to_gpu(&self, scattering_a: [f64; 4], scattering_b: [f64; 4]) -> FrameGpu {
        let (right, up, forward) = self.basis();
        let vec3 =
            |v: DVec3| -> [f32; 3] { Vec3::new(v.x as f32, v.y as f32, v.z as f32).to_array() };
        FrameGpu {
            camera_km: vec3(self.camera_km),
            tan_half_fov: (0.5 * self.fov_deg.to_radians()).tan() as f32,
            right: vec3(right),
            aspect: (self.width as f64 / self.height as f64) as f32,
            up: vec3(up),
            exposure: self.exposure as f32,
            forward: vec3(forward),
            sun_angular_radius: self.sun_angular_radius_rad as f32,
            sun_direction: vec3(self.sun.normalize()),
            flags: self.flags,
            scattering_a: scattering_a.map(|value| value as f32),
            scattering_b: scattering_b.map(|value| value as f32),
            low_albedo: LOW_ALBEDO,
            high_albedo: HIGH_ALBEDO,
            size: [self.width, self.height],
            tonemap: match self.tonemap {
                Tonemap::Hable => 0,
                Tonemap::Aces => 1,
                Tonemap::Linear => 2,
            },
            frame_index: self.frame_index,
            fog: self.fog.unwrap_or_default(),
        }
    }
}

/// Member offsets of [`FrameGpu`], for the layout test against naga.
pub fn mirrored_layout() -> (&'static str, usize, Vec<(&'static str, usize)>) {
    use std::mem::{offset_of, size_of};
    (
        "Frame",
        size_of::<FrameGpu>(),
        vec![
            ("camera_km", offset_of!(FrameGpu, camera_km)),
            ("tan_half_fov", offset_of!(FrameGpu, tan_half_fov)),
            ("right", offset_of!(FrameGpu, right)),
            ("aspect", offset_of!(FrameGpu, aspect)),
            ("up", offset_of!(FrameGpu, up)),
            ("exposure", offset_of!(FrameGpu, exposure)),
            ("forward", offset_of!(FrameGpu, forward)),
            (
                "sun_angular_radius",
                offset_of!(FrameGpu, sun_angular_radius),
            ),
            ("sun_direction", offset_of!(FrameGpu, sun_direction)),
            ("flags", offset_of!(FrameGpu, flags)),
            ("scattering_a", offset_of!(FrameGpu, scattering_a)),
            ("scattering_b", offset_of!(FrameGpu, scattering_b)),
            ("low_albedo", offset_of!(FrameGpu, low_albedo)),
            ("high_albedo", offset_of!(FrameGpu, high_albedo)),
            ("size", offset_of!(FrameGpu, size)),
            ("tonemap", offset_of!(FrameGpu, tonemap)),
            ("frame_index", offset_of!(FrameGpu, frame_index)),
            ("fog", offset_of!(FrameGpu, fog)),
        ],
    )
}
