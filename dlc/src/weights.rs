//! A trained model's parameters as a safetensors file (`docs/dlc.md#weights-files`): one f32 tensor
//! per parameter, named by its path in the three groups (`world.encoder.convs.0.weight`,
//! `world.rssm.gru.input.bias`, `actor.mlp.layers.4.weight`, …), in burn's layouts (a dense weight is
//! `[in, out]`, a conv weight `[out, in, k, k]`, a transposed conv's `[in, out, k, k]`). The metadata
//! holds one key, [`META_KEY`], whose JSON value names the format, the stage and the whole config, so
//! the file alone rebuilds the networks. One key because safetensors writes its metadata map in hash
//! order: with one entry the file's bytes are a function of the weights.
//!
//! Stage checkpoints write this file beside them (`ckpt-00060.safetensors`); `harness export` writes
//! it for any checkpoint; `checkpoint:FILE.safetensors` and `baseline:` agents race from it.

use crate::config::DlcConfig;
use crate::model::Nets;
use crate::rssm::ACT;
use anyhow::{Context, Result, anyhow, bail};
use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor};
use foundation::files::write_atomic;
use safetensors::tensor::{Dtype, TensorView};
use safetensors::{SafeTensors, serialize};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// The safetensors metadata key that holds [`WeightsMeta`] as JSON.
pub const META_KEY: &str = "mcr_dlc";
/// The value of [`WeightsMeta::format`] this version writes and reads.
pub const FORMAT: &str = "mcr-dlc-weights-1";

/// What a weights file says about itself.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WeightsMeta {
    pub format: String,
    /// Self-play races trained when the weights were taken.
    pub races_done: usize,
    pub train_steps: u64,
    pub config: DlcConfig,
}

/// One parameter: its name, shape and values.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedParam {
    pub name: String,
    pub shape: Vec<usize>,
    pub values: Vec<f32>,
}

/// Module path of the parameter being visited: burn calls `enter_module` with each field name (and
/// each index of a `Vec`) on the way down.
#[derive(Default)]
struct ModulePath {
    parts: Vec<String>,
}

impl ModulePath {
    fn enter(&mut self, name: &str) {
        self.parts.push(name.to_string());
    }
    fn exit(&mut self) {
        self.parts.pop();
    }
    fn name(&self, prefix: &str) -> String {
        std::iter::once(prefix)
            .chain(self.parts.iter().map(String::as_str))
            .collect::<Vec<_>>()
            .join(".")
    }
}

struct Collect<'a> {
    prefix: &'a str,
    path: ModulePath,
    /// Collect these gradients of the parameters instead of their values (a parameter without one
    /// is left out).
    grads: Option<&'a GradientsParams>,
    out: Vec<NamedParam>,
}

impl ModuleVisitor for Collect<'_> {
    fn enter_module(&mut self, name: &str, _container: &str) {
        self.path.enter(name);
    }
    fn exit_module(&mut self, _name: &str, _container: &str) {
        self.path.exit();
    }
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        let t = match self.grads {
            None => p.val(),
            Some(g) => match g.get::<D>(p.id) {
                Some(g) => g,
                None => return,
            },
        };
        self.out.push(NamedParam {
            name: self.path.name(self.prefix),
            shape: t.dims().to_vec(),
            values: crate::nets::to_vec(t),
        });
    }
}

/// Every float parameter of `m`, named `PREFIX.field.…`, in visit order.
pub fn named_params<M: Module>(prefix: &str, m: &M) -> Vec<NamedParam> {
    let mut c = Collect {
        prefix,
        path: ModulePath::default(),
        grads: None,
        out: vec![],
    };
    m.visit(&mut c);
    c.out
}

/// The gradient in `grads` of every float parameter of `m` that has one, named as
/// [`named_params`] names the parameter.
pub fn named_grads<M: Module>(prefix: &str, m: &M, grads: &GradientsParams) -> Vec<NamedParam> {
    let mut c = Collect {
        prefix,
        path: ModulePath::default(),
        grads: Some(grads),
        out: vec![],
    };
    m.visit(&mut c);
    c.out
}

/// The three groups' parameters, world then value then actor.
pub fn nets_params(nets: &Nets) -> Vec<NamedParam> {
    let mut v = named_params("world", &nets.world);
    v.extend(named_params("value", &nets.value));
    v.extend(named_params("actor", &nets.actor));
    v
}

struct F32View<'a> {
    shape: &'a [usize],
    bytes: Vec<u8>,
}

impl safetensors::View for F32View<'_> {
    fn dtype(&self) -> Dtype {
        Dtype::F32
    }
    fn shape(&self) -> &[usize] {
        self.shape
    }
    fn data(&self) -> std::borrow::Cow<'_, [u8]> {
        std::borrow::Cow::Borrowed(&self.bytes)
    }
    fn data_len(&self) -> usize {
        self.bytes.len()
    }
}

/// The safetensors bytes of `nets` (deterministic: the same weights give the same bytes).
pub fn encode(meta: &WeightsMeta, nets: &Nets) -> Result<Vec<u8>> {
    encode_tensors(&nets_params(nets), &serde_json::to_string(meta)?)
}

/// The safetensors bytes of `params` with `meta` under [`META_KEY`].
pub fn encode_tensors(params: &[NamedParam], meta: &str) -> Result<Vec<u8>> {
    let views: Vec<(String, F32View)> = params
        .iter()
        .map(|p| {
            let bytes = p.values.iter().flat_map(|x| x.to_le_bytes()).collect();
            (
                p.name.clone(),
                F32View {
                    shape: &p.shape,
                    bytes,
                },
            )
        })
        .collect();
    let info = HashMap::from([(META_KEY.to_string(), meta.to_string())]);
    serialize(views, Some(info)).map_err(|e| anyhow!("encoding safetensors: {e}"))
}

/// Writes `nets` to `path` atomically.
pub fn save(path: &Path, meta: &WeightsMeta, nets: &Nets) -> Result<()> {
    write_atomic(path, &encode(meta, nets)?)
}

/// A weights file read back: its metadata and its tensors by name.
pub struct WeightsFile {
    pub meta: WeightsMeta,
    pub tensors: BTreeMap<String, (Vec<usize>, Vec<f32>)>,
}

/// Reads and checks a weights file: safetensors framing, the metadata, f32 tensors.
pub fn read(path: &Path) -> Result<WeightsFile> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let shown = path.display();
    let st = SafeTensors::deserialize(&bytes)
        .map_err(|e| anyhow!("{shown}: not a valid safetensors file ({e})"))?;
    let (_, md) = SafeTensors::read_metadata(&bytes)
        .map_err(|e| anyhow!("{shown}: not a valid safetensors file ({e})"))?;
    let json = md
        .metadata()
        .as_ref()
        .and_then(|m| m.get(META_KEY))
        .ok_or_else(|| {
            anyhow!(
                "{shown}: no `{META_KEY}` metadata: not an mcr-bench weights file (write one with `harness export --checkpoint DIR@N --out FILE.safetensors`)"
            )
        })?;
    let meta: WeightsMeta = serde_json::from_str(json)
        .with_context(|| format!("{shown}: bad `{META_KEY}` metadata"))?;
    if meta.format != FORMAT {
        bail!(
            "{shown}: weights format {:?}, this version reads {FORMAT:?}",
            meta.format
        );
    }
    meta.config
        .validate()
        .map_err(|e| anyhow!("{shown}: invalid config in the weights file: {e}"))?;
    let mut tensors = BTreeMap::new();
    for (name, view) in st.tensors() {
        tensors.insert(
            name.clone(),
            f32_tensor(&name, &view).map_err(|e| anyhow!("{shown}: {e}"))?,
        );
    }
    Ok(WeightsFile { meta, tensors })
}

fn f32_tensor(name: &str, v: &TensorView) -> Result<(Vec<usize>, Vec<f32>), String> {
    if v.dtype() != Dtype::F32 {
        return Err(format!("tensor {name} is {:?}, expected F32", v.dtype()));
    }
    let vals: Vec<f32> = v
        .data()
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect();
    finite(name, &vals)?;
    Ok((v.shape().to_vec(), vals))
}

/// A parameter holding NaN or an infinity would act `[nan nan nan]`: refused, naming where.
pub fn finite(name: &str, vals: &[f32]) -> Result<(), String> {
    match vals.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(format!(
            "tensor {name} holds {} at element {i}: not a usable parameter",
            vals[i]
        )),
        None => Ok(()),
    }
}

/// The config's network sizes against the tensors that carry them, checked before the model of the
/// config is built (and allocated): metadata that does not describe its own tensors is an error
/// naming the field, never an allocation the size of the metadata's claim.
fn sizes_match(
    c: &DlcConfig,
    tensors: &BTreeMap<String, (Vec<usize>, Vec<f32>)>,
) -> Result<(), String> {
    let n = c.method.cell_agents();
    let checks = [
        (
            "cnn_depth",
            c.cnn_depth,
            "world.encoder.convs.0.weight",
            0,
            c.cnn_depth,
        ),
        (
            "head_units",
            c.head_units,
            "actor.mlp.layers.0.bias",
            0,
            c.head_units,
        ),
        (
            "deter",
            c.deter,
            "world.rssm.gru.hidden.weight",
            0,
            n * c.deter,
        ),
        (
            "stoch",
            c.stoch,
            "world.rssm.img_in.weight",
            0,
            n * (c.stoch + ACT),
        ),
        (
            "rssm_hidden",
            c.rssm_hidden,
            "world.rssm.img_in.weight",
            1,
            n * c.rssm_hidden,
        ),
    ];
    for (field, value, name, axis, want) in checks {
        let Some((shape, _)) = tensors.get(name) else {
            return Err(format!(
                "tensor {name} is missing (it carries config.{field} = {value})"
            ));
        };
        if shape.get(axis) != Some(&want) {
            return Err(format!(
                "config.{field} = {value} does not match tensor {name} of shape {shape:?} (axis {axis} should be {want} for a {} model)",
                c.method
            ));
        }
    }
    Ok(())
}

/// Replaces each parameter by the file's tensor of the same name; remembers the first problem.
struct Fill<'a> {
    prefix: &'a str,
    path: ModulePath,
    tensors: &'a mut BTreeMap<String, (Vec<usize>, Vec<f32>)>,
    error: Option<String>,
}

impl ModuleMapper for Fill<'_> {
    fn enter_module(&mut self, name: &str, _container: &str) {
        self.path.enter(name);
    }
    fn exit_module(&mut self, _name: &str, _container: &str) {
        self.path.exit();
    }
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let name = self.path.name(self.prefix);
        let (id, t, mapper) = param.consume();
        let dims = t.dims().to_vec();
        let Some((shape, vals)) = self.tensors.remove(&name) else {
            self.error.get_or_insert(format!(
                "tensor {name} is missing (expected shape {dims:?})"
            ));
            return Param::from_mapped_value(id, t, mapper);
        };
        if shape != dims {
            self.error.get_or_insert(format!(
                "tensor {name} has shape {shape:?}, the model of its config expects {dims:?}"
            ));
            return Param::from_mapped_value(id, t, mapper);
        }
        Param::from_mapped_value(id, crate::nets::with_values(&t, vals), mapper)
    }
}

fn fill<M: Module>(
    prefix: &str,
    m: M,
    tensors: &mut BTreeMap<String, (Vec<usize>, Vec<f32>)>,
) -> Result<M, String> {
    let mut f = Fill {
        prefix,
        path: ModulePath::default(),
        tensors,
        error: None,
    };
    let m = m.map(&mut f);
    f.error.map_or(Ok(m), Err)
}

/// The networks of a weights file, built on `device` from the file's own config.
pub fn load(path: &Path, device: &Device) -> Result<(WeightsMeta, Nets)> {
    let WeightsFile { meta, mut tensors } = read(path)?;
    sizes_match(&meta.config, &tensors).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let nets = Nets::new(&meta.config, device);
    let ctx = |e: String| {
        anyhow!(
            "{}: {e} (a {} model of preset {})",
            path.display(),
            meta.config.method,
            meta.config.preset
        )
    };
    let world = fill("world", nets.world, &mut tensors).map_err(ctx)?;
    let value = fill("value", nets.value, &mut tensors).map_err(ctx)?;
    let actor = fill("actor", nets.actor, &mut tensors).map_err(ctx)?;
    if let Some(extra) = tensors.keys().next() {
        bail!(
            "{}: tensor {extra} is not a parameter of the {} model of its config ({} unexpected tensors)",
            path.display(),
            meta.config.method,
            tensors.len()
        );
    }
    Ok((
        meta,
        Nets {
            world,
            value,
            actor,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Method;

    fn tmp(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("mcr-weights-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn meta(cfg: &DlcConfig) -> WeightsMeta {
        WeightsMeta {
            format: FORMAT.into(),
            races_done: 7,
            train_steps: 42,
            config: cfg.clone(),
        }
    }

    /// Every parameter goes out under a unique dotted name and comes back bit for bit, for all
    /// three methods; the bytes depend only on the weights.
    #[test]
    fn round_trip_is_exact_and_deterministic() {
        let d = crate::default_device();
        let dir = tmp("rt");
        for m in Method::ALL {
            let cfg = DlcConfig::smoke(m, 5);
            let nets = Nets::new(&cfg, &d);
            let p = dir.join(format!("{m}.safetensors"));
            save(&p, &meta(&cfg), &nets).unwrap();
            assert_eq!(
                std::fs::read(&p).unwrap(),
                encode(&meta(&cfg), &nets).unwrap()
            );
            let (back_meta, back) = load(&p, &d).unwrap();
            assert_eq!(back_meta.races_done, 7);
            assert_eq!(back_meta.config.method, m);
            let (a, b) = (nets_params(&nets), nets_params(&back));
            assert_eq!(a, b);
            let names: std::collections::BTreeSet<_> = a.iter().map(|p| p.name.clone()).collect();
            assert_eq!(names.len(), a.len(), "names are unique");
            assert!(names.contains("world.encoder.convs.0.weight"), "{names:?}");
            assert!(names.contains("world.rssm.gru.input.weight"));
            assert!(names.contains("actor.mlp.layers.4.bias"));
            assert_eq!(
                names.contains("world.observer.convs.0.weight"),
                m == Method::Dlc
            );
            assert_eq!(
                a.len(),
                crate::nets::read_params(&nets.world).len()
                    + crate::nets::read_params(&nets.value).len()
                    + crate::nets::read_params(&nets.actor).len()
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    fn rewrite(
        src: &WeightsFile,
        edit: impl FnOnce(&mut BTreeMap<String, (Vec<usize>, Vec<f32>)>, &mut WeightsMeta),
    ) -> Vec<u8> {
        let mut t = src.tensors.clone();
        let mut m = src.meta.clone();
        edit(&mut t, &mut m);
        let views: Vec<(String, F32View)> = t
            .iter()
            .map(|(n, (s, v))| {
                (
                    n.clone(),
                    F32View {
                        shape: s,
                        bytes: v.iter().flat_map(|x| x.to_le_bytes()).collect(),
                    },
                )
            })
            .collect();
        let info = HashMap::from([(META_KEY.to_string(), serde_json::to_string(&m).unwrap())]);
        serialize(views, Some(info)).unwrap()
    }

    /// A missing, mis-shaped or unexpected tensor, another format or no metadata: an error that
    /// names the tensor and the shape the config expects.
    #[test]
    fn bad_files_are_errors_naming_the_tensor() {
        let d = crate::default_device();
        let dir = tmp("bad");
        let cfg = DlcConfig::smoke(Method::Joint, 1);
        let good = dir.join("good.safetensors");
        save(&good, &meta(&cfg), &Nets::new(&cfg, &d)).unwrap();
        let src = read(&good).unwrap();
        let name = "world.reward.layers.0.weight";
        let shape = src.tensors[name].0.clone();
        let cases: Vec<(Vec<u8>, String)> = vec![
            (
                rewrite(&src, |t, _| {
                    t.remove(name);
                }),
                format!("tensor {name} is missing (expected shape {shape:?})"),
            ),
            (
                rewrite(&src, |t, _| {
                    t.get_mut(name).unwrap().0 = vec![shape[1], shape[0]];
                }),
                format!("expects {shape:?}"),
            ),
            (
                rewrite(&src, |t, _| {
                    t.insert("actor.extra".into(), (vec![1], vec![0.0]));
                }),
                "tensor actor.extra is not a parameter".into(),
            ),
            (
                rewrite(&src, |_, m| m.format = "other".into()),
                "this version reads".into(),
            ),
            (
                rewrite(&src, |_, m| m.config.method = Method::Individual),
                "individual".into(),
            ),
            // Metadata that does not describe its tensors is caught before the model is built: a
            // size past the bounds by the config's validation, a plausible one by the tensors.
            (
                rewrite(&src, |_, m| m.config.deter = 100_000_000),
                "deter must be at most 2048 (got 100000000)".into(),
            ),
            (
                rewrite(&src, |_, m| m.config.deter = 1000),
                "config.deter = 1000 does not match tensor world.rssm.gru.hidden.weight".into(),
            ),
            (
                rewrite(&src, |_, m| m.config.head_units = 2000),
                "config.head_units = 2000 does not match tensor actor.mlp.layers.0.bias".into(),
            ),
            (
                rewrite(&src, |t, _| t.get_mut(name).unwrap().1[3] = f32::NAN),
                format!("tensor {name} holds NaN at element 3"),
            ),
            (
                rewrite(&src, |t, _| t.get_mut(name).unwrap().1[0] = f32::INFINITY),
                format!("tensor {name} holds inf at element 0"),
            ),
            (
                b"not safetensors".to_vec(),
                "not a valid safetensors file".into(),
            ),
            (
                serialize(Vec::<(String, F32View)>::new(), None).unwrap(),
                "not an mcr-bench weights file".into(),
            ),
        ];
        for (i, (bytes, want)) in cases.into_iter().enumerate() {
            let p = dir.join(format!("bad{i}.safetensors"));
            std::fs::write(&p, bytes).unwrap();
            let e = format!(
                "{:#}",
                load(&p, &d)
                    .err()
                    .unwrap_or_else(|| panic!("case {i} loaded"))
            );
            assert!(e.contains(&want), "case {i}: {e}");
            assert!(
                e.contains(&p.display().to_string()),
                "case {i} names the file: {e}"
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
