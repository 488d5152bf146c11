//! Animation: a scene file's `[animation]` table of keyframed tracks that move objects,
//! lights and the camera over a duration. Each frame is an ordinary [`Scene`], evaluated on
//! the host in floating point and prepared like any other; the kernels never see time.
//!
//! A track names its target (`camera`, `lights[i]`, `objects[i]` or an object's `name`) and
//! its keys; a key sets some of the target's fields at time `t`. Each field follows the keys
//! that set it: held before the first and after the last, and between two keys blended
//! linearly or, with `interpolation = "smooth"`, by smoothstep (zero velocity at every key).
//! Rotations blend their degrees, so 0 → 360 is a whole turn.

use std::ops::Range;

use glam::Vec3;
use serde::{Deserialize, Deserializer};
use toml::Spanned;

use crate::error::SceneError;
use crate::placement::{Placement, Scale};
use crate::scene::{array3, Mesh, Scene, Volume};

/// How a field moves between two keys.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Interpolation {
    #[default]
    Linear,
    /// Smoothstep: eases out of each key and into the next.
    Smooth,
}

/// What a track moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    Camera,
    Light(usize),
    Object(usize),
}

impl Target {
    /// The key fields this kind of target has.
    fn fields(self) -> &'static [&'static str] {
        match self {
            Target::Camera => &["eye", "target", "fov_deg"],
            Target::Light(_) => &["position", "color", "intensity"],
            Target::Object(_) => &["translate", "rotate_deg", "scale"],
        }
    }
}

fn some_array3<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f32; 3]>, D::Error> {
    array3(d).map(Some)
}

/// One keyframe as the file writes it: the time and the fields it sets.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyFile {
    t: f32,
    #[serde(default, deserialize_with = "some_array3")]
    translate: Option<[f32; 3]>,
    #[serde(default, deserialize_with = "some_array3")]
    rotate_deg: Option<[f32; 3]>,
    scale: Option<Scale>,
    #[serde(default, deserialize_with = "some_array3")]
    position: Option<[f32; 3]>,
    #[serde(default, deserialize_with = "some_array3")]
    color: Option<[f32; 3]>,
    intensity: Option<f32>,
    #[serde(default, deserialize_with = "some_array3")]
    eye: Option<[f32; 3]>,
    #[serde(default, deserialize_with = "some_array3")]
    target: Option<[f32; 3]>,
    fov_deg: Option<f32>,
}

/// A track as the file writes it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackFile {
    target: Spanned<String>,
    #[serde(default)]
    interpolation: Interpolation,
    keys: Vec<Spanned<KeyFile>>,
}

/// The `[animation]` table as the file writes it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnimationFile {
    /// Seconds.
    duration: Spanned<f32>,
    /// Frames per second.
    #[serde(default = "default_fps")]
    fps: Spanned<f32>,
    #[serde(default)]
    tracks: Vec<TrackFile>,
}

fn default_fps() -> Spanned<f32> {
    Spanned::new(0..0, 24.0)
}

/// Longest animation, and most frames per second, that a file may ask for.
pub const MAX_DURATION: f32 = 3600.0;
pub const MAX_FPS: f32 = 240.0;

/// One key: its time and its fields, one `Vec3` each (scalars in `x`).
#[derive(Clone, Debug, PartialEq)]
pub struct Key {
    pub t: f32,
    pub fields: Vec<(&'static str, Vec3)>,
}

impl Key {
    fn get(&self, field: &str) -> Option<Vec3> {
        self.fields.iter().find(|(f, _)| *f == field).map(|f| f.1)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    pub target: Target,
    pub interpolation: Interpolation,
    /// In increasing time.
    pub keys: Vec<Key>,
}

impl Track {
    /// The value of `field` at time `t`, or `None` when no key sets it.
    pub fn value(&self, field: &str, t: f32) -> Option<Vec3> {
        let keyed: Vec<(f32, Vec3)> = self
            .keys
            .iter()
            .filter_map(|k| k.get(field).map(|v| (k.t, v)))
            .collect();
        let (first, last) = (keyed.first()?, keyed.last()?);
        if t <= first.0 {
            return Some(first.1);
        }
        if t >= last.0 {
            return Some(last.1);
        }
        let next = keyed.iter().position(|k| k.0 > t)?;
        let (a, b) = (keyed[next - 1], keyed[next]);
        let u = (t - a.0) / (b.0 - a.0);
        let u = match self.interpolation {
            Interpolation::Linear => u,
            Interpolation::Smooth => u * u * (3.0 - 2.0 * u),
        };
        Some(a.1.lerp(b.1, u))
    }
}

/// An object that tracks move: its meshes' places in the scene and their object-space copies.
#[derive(Clone, Debug)]
pub struct AnimatedObject {
    pub object: usize,
    pub meshes: Range<usize>,
    pub local: Vec<Mesh>,
    pub placement: Placement,
}

/// A scene file's animation.
#[derive(Clone, Debug)]
pub struct Animation {
    pub duration: f32,
    pub fps: f32,
    pub tracks: Vec<Track>,
    /// Every object a track moves, in object order.
    pub objects: Vec<AnimatedObject>,
}

/// Line (1-based) of byte `offset` of `text`.
pub fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

impl AnimationFile {
    /// Checks every track and key and resolves the targets against the file's objects (by
    /// index or `name`) and lights; errors say the line and the field.
    pub fn check(
        self,
        text: &str,
        object_names: &[Option<String>],
        lights: usize,
    ) -> Result<(Animation, Vec<usize>), String> {
        let at = |span: Range<usize>, field: &str, message: String| {
            format!("line {}: {field}: {message}", line_of(text, span.start))
        };
        let duration = *self.duration.get_ref();
        if !(duration.is_finite() && duration > 0.0 && duration <= MAX_DURATION) {
            return Err(at(
                self.duration.span(),
                "animation.duration",
                format!("must be in (0, {MAX_DURATION}] seconds, got {duration}"),
            ));
        }
        let fps = *self.fps.get_ref();
        if !(fps.is_finite() && fps > 0.0 && fps <= MAX_FPS) {
            return Err(at(
                self.fps.span(),
                "animation.fps",
                format!("must be in (0, {MAX_FPS}], got {fps}"),
            ));
        }
        let mut tracks = Vec::new();
        for (i, track) in self.tracks.into_iter().enumerate() {
            let name = format!("animation.tracks[{i}]");
            let target = resolve(track.target.get_ref(), object_names, lights)
                .map_err(|m| at(track.target.span(), &format!("{name}.target"), m))?;
            if track.keys.is_empty() {
                return Err(at(
                    track.target.span(),
                    &format!("{name}.keys"),
                    "a track needs at least one key".into(),
                ));
            }
            let mut keys: Vec<Key> = Vec::new();
            for (k, spanned) in track.keys.into_iter().enumerate() {
                let span = spanned.span();
                let key_name = format!("{name}.keys[{k}]");
                let key = check_key(spanned.into_inner(), target, duration)
                    .map_err(|m| at(span.clone(), &key_name, m))?;
                if let Some(prev) = keys.last() {
                    if key.t <= prev.t {
                        return Err(at(
                            span,
                            &format!("{key_name}.t"),
                            format!(
                                "keys must be in increasing time: {} is not after the previous key's {}",
                                key.t, prev.t
                            ),
                        ));
                    }
                }
                keys.push(key);
            }
            tracks.push(Track {
                target,
                interpolation: track.interpolation,
                keys,
            });
        }
        let mut moved: Vec<usize> = tracks
            .iter()
            .filter_map(|t| match t.target {
                Target::Object(o) => Some(o),
                _ => None,
            })
            .collect();
        moved.sort_unstable();
        moved.dedup();
        Ok((
            Animation {
                duration,
                fps,
                tracks,
                objects: vec![],
            },
            moved,
        ))
    }
}

/// A track's target by name: `camera`, `lights[i]`, `objects[i]` or an object's `name`.
fn resolve(name: &str, object_names: &[Option<String>], lights: usize) -> Result<Target, String> {
    let indexed = |prefix: &str, len: usize| -> Option<Result<usize, String>> {
        let i = name.strip_prefix(prefix)?.strip_suffix(']')?;
        Some(match i.parse::<usize>() {
            Ok(i) if i < len => Ok(i),
            _ => Err(format!(
                "`{name}`: the file has {len} {}",
                prefix.trim_end_matches('[')
            )),
        })
    };
    if name == "camera" {
        return Ok(Target::Camera);
    }
    if let Some(i) = indexed("lights[", lights) {
        return i.map(Target::Light);
    }
    if let Some(i) = indexed("objects[", object_names.len()) {
        return i.map(Target::Object);
    }
    if let Some(i) = object_names.iter().position(|n| n.as_deref() == Some(name)) {
        return Ok(Target::Object(i));
    }
    let names: Vec<&str> = object_names.iter().flatten().map(String::as_str).collect();
    Err(format!(
        "unknown target `{name}`: use `camera`, `lights[i]`, `objects[i]` or an object's `name` ({})",
        if names.is_empty() {
            "no object has one".to_string()
        } else {
            names.join(", ")
        }
    ))
}

/// A key's fields, each finite and allowed for the target.
fn check_key(key: KeyFile, target: Target, duration: f32) -> Result<Key, String> {
    if !(key.t.is_finite() && (0.0..=duration).contains(&key.t)) {
        return Err(format!(
            "`t` must be in 0..={duration} (the duration), got {}",
            key.t
        ));
    }
    let scalar = |v: Option<f32>| v.map(Vec3::splat);
    let scale = match key.scale {
        Some(s) => Some(s.to_vec3()?),
        None => None,
    };
    let given = [
        ("translate", key.translate.map(Vec3::from)),
        ("rotate_deg", key.rotate_deg.map(Vec3::from)),
        ("scale", scale),
        ("position", key.position.map(Vec3::from)),
        ("color", key.color.map(Vec3::from)),
        ("intensity", scalar(key.intensity)),
        ("eye", key.eye.map(Vec3::from)),
        ("target", key.target.map(Vec3::from)),
        ("fov_deg", scalar(key.fov_deg)),
    ];
    let mut fields = Vec::new();
    for (field, value) in given {
        let Some(v) = value else { continue };
        if !target.fields().contains(&field) {
            return Err(format!(
                "`{field}` does not apply to this target; its fields are {}",
                target.fields().join(", ")
            ));
        }
        if !v.is_finite() {
            return Err(format!(
                "`{field}` must be finite, got {:?}",
                if field == "intensity" || field == "fov_deg" {
                    vec![v.x]
                } else {
                    v.to_array().to_vec()
                }
            ));
        }
        if field == "scale" && v.abs().min_element() == 0.0 {
            return Err(format!("`scale` must be non-zero, got {:?}", v.to_array()));
        }
        fields.push((field, v));
    }
    if fields.is_empty() {
        return Err(format!(
            "the key sets nothing: give one of {}",
            target.fields().join(", ")
        ));
    }
    Ok(Key { t: key.t, fields })
}

impl Animation {
    /// Frame times: `--frames N` spreads N frames over the duration, else one frame every
    /// `1/fps` seconds (the file's or `--fps`); with the frame rate they play at.
    pub fn frame_times(&self, frames: Option<u32>, fps: Option<f32>) -> (Vec<f32>, f32) {
        match frames {
            Some(n) => {
                let n = n.max(1);
                let step = self.duration / n as f32;
                ((0..n).map(|i| i as f32 * step).collect(), 1.0 / step)
            }
            None => {
                let fps = fps.unwrap_or(self.fps);
                let n = ((self.duration * fps).round() as u32).max(1);
                ((0..n).map(|i| i as f32 / fps).collect(), fps)
            }
        }
    }

    /// The scene at time `t`: `base` (the file's scene, as at no time) with every track
    /// applied; checked like any scene, errors naming the time.
    pub fn scene_at(&self, base: &Scene, t: f32) -> Result<Scene, SceneError> {
        let mut scene = base.clone();
        let at = |m: String| SceneError::Invalid(format!("animation at t = {t} s: {m}"));
        for track in &self.tracks {
            let value = |field| track.value(field, t);
            let set3 = |slot: &mut [f32; 3], field| {
                if let Some(v) = value(field) {
                    *slot = v.to_array();
                }
            };
            let set1 = |slot: &mut f32, field| {
                if let Some(v) = value(field) {
                    *slot = v.x;
                }
            };
            match track.target {
                Target::Camera => {
                    let c = &mut scene.camera;
                    set3(&mut c.eye, "eye");
                    set3(&mut c.target, "target");
                    set1(&mut c.fov_deg, "fov_deg");
                }
                Target::Light(i) => {
                    let l = &mut scene.lights[i];
                    set3(&mut l.position, "position");
                    set3(&mut l.color, "color");
                    set1(&mut l.intensity, "intensity");
                }
                Target::Object(o) => {
                    let object = self
                        .objects
                        .iter()
                        .find(|a| a.object == o)
                        .expect("every moved object's geometry is kept when loading");
                    let mut place = object.placement;
                    if let Some(v) = value("translate") {
                        place.translate = v;
                    }
                    if let Some(v) = value("rotate_deg") {
                        place.rotate_deg = v;
                    }
                    if let Some(v) = value("scale") {
                        place.scale = v;
                    }
                    place
                        .check()
                        .map_err(|m| at(format!("objects[{o}]: {m}")))?;
                    for (slot, local) in object.meshes.clone().zip(&object.local) {
                        scene.meshes[slot] = place.place(local).map_err(&at)?;
                    }
                }
            }
        }
        scene.moving_meshes = self.objects.iter().flat_map(|o| o.meshes.clone()).collect();
        scene.validate().map_err(|e| at(e.to_string()))?;
        Ok(scene)
    }

    /// The volume every frame is voxelized in: the file's `[volume]`, else the cube fitted
    /// to the geometry at every key and at 256 even steps of the duration. It depends on the
    /// animation alone (not on the frames rendered), so what does not move voxelizes the same
    /// in every frame, and `render --time T` is `animate`'s frame at `T`.
    pub fn volume(&self, base: &Scene, resolution: u32, margin: f32) -> Result<Volume, SceneError> {
        if let Some(v) = &base.volume {
            return Ok(Volume {
                resolution,
                ..v.clone()
            });
        }
        let keys = self.tracks.iter().flat_map(|t| t.keys.iter().map(|k| k.t));
        let steps = (0..=256).map(|i| self.duration * i as f32 / 256.0);
        let mut all: Option<(Vec3, Vec3)> = None;
        for t in keys.chain(steps) {
            if let Some((lo, hi)) = self.scene_at(base, t)?.bounds() {
                all = Some(match all {
                    Some((a, b)) => (a.min(lo), b.max(hi)),
                    None => (lo, hi),
                });
            }
        }
        let bounds = all.ok_or_else(|| {
            SceneError::Invalid(format!("scene `{}` has no triangles", base.name))
        })?;
        Volume::fit(bounds, resolution, margin)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(interpolation: Interpolation) -> Track {
        let key = |t, x| Key {
            t,
            fields: vec![("translate", Vec3::new(x, 0.0, 0.0))],
        };
        Track {
            target: Target::Object(0),
            interpolation,
            keys: vec![key(1.0, 0.0), key(3.0, 2.0)],
        }
    }

    #[test]
    fn fields_hold_outside_the_keys_and_blend_between() {
        let linear = track(Interpolation::Linear);
        let x = |t| linear.value("translate", t).unwrap().x;
        assert_eq!(
            (x(0.0), x(1.0), x(2.0), x(3.0), x(9.0)),
            (0.0, 0.0, 1.0, 2.0, 2.0)
        );
        let smooth = track(Interpolation::Smooth);
        let s = |t| smooth.value("translate", t).unwrap().x;
        assert_eq!(s(2.0), 1.0);
        assert!(s(1.5) < x(1.5) && s(2.5) > x(2.5), "smoothstep eases");
        assert_eq!(linear.value("scale", 2.0), None);
    }
}
