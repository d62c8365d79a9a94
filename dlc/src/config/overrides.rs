//! `--set KEY=VALUE` on top of a preset.

use super::{ConfigError, DlcConfig};

impl DlcConfig {
    /// Applies `KEY=VALUE` overrides (`harness train --set actor_lr=4e-4 --set races=40`): VALUE is read
    /// as JSON (numbers, booleans, `[2,1,1]`), else as a string. An unknown key or a value of the wrong
    /// type is an error naming the valid keys; the result is validated. `method` and `seed` have their
    /// own flags and cannot be set here. The overridden config is what `config.json` records.
    pub fn with_overrides<S: AsRef<str>>(&self, sets: &[S]) -> Result<Self, ConfigError> {
        if sets.is_empty() {
            return Ok(self.clone());
        }
        let mut v = serde_json::to_value(self).expect("config serialises");
        let obj = v.as_object_mut().expect("config is an object");
        // A field `config.json` leaves out at its default can be set too.
        obj.entry("simd_math").or_insert(self.simd_math.into());
        obj.entry("direct_convs")
            .or_insert(self.direct_convs.into());
        let keys: Vec<String> = obj
            .keys()
            .filter(|k| !matches!(k.as_str(), "method" | "seed"))
            .cloned()
            .collect();
        let mut out = self.clone();
        for set in sets {
            let set = set.as_ref();
            let bad = |why: String| ConfigError::BadOverride {
                set: set.to_string(),
                why,
            };
            let (key, val) = set
                .split_once('=')
                .ok_or_else(|| bad("expected KEY=VALUE".into()))?;
            let key = key.trim();
            if !keys.iter().any(|k| k == key) {
                return Err(bad(format!(
                    "unknown key {key:?}; valid keys: {}",
                    keys.join(", ")
                )));
            }
            let val = serde_json::from_str(val.trim())
                .unwrap_or_else(|_| serde_json::Value::String(val.trim().to_string()));
            let old = obj.insert(key.to_string(), val);
            // Parse after every key, so a bad value's error names its key.
            out = serde_json::from_value(serde_json::Value::Object(obj.clone())).map_err(|e| {
                let was = old.map(|o| o.to_string()).unwrap_or_default();
                bad(format!("{e} (the preset has {key}={was})"))
            })?;
        }
        out.validate()?;
        Ok(out)
    }
}
