//! Every field's range, checked before anything is allocated.

use super::{ConfigError, DlcConfig, conv_geometry};

impl DlcConfig {
    /// Every field checked; the message names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if conv_geometry(self.image_size).is_none() {
            return Err(ConfigError::Invalid(format!(
                "image_size must be 96 or 32 (got {})",
                self.image_size
            )));
        }
        let pos = [
            ("cnn_depth", self.cnn_depth),
            ("deter", self.deter),
            ("stoch", self.stoch),
            ("rssm_hidden", self.rssm_hidden),
            ("head_units", self.head_units),
            ("horizon", self.horizon),
            ("batch", self.batch),
            ("seq_len", self.seq_len),
            ("action_repeat", self.action_repeat),
            ("replay_races", self.replay_races),
            ("checkpoint_every", self.checkpoint_every),
            ("resume_every", self.resume_every),
            ("race_steps", self.race_steps as usize),
        ];
        for (name, v) in pos {
            if v == 0 {
                return Err(ConfigError::Invalid(format!("{name} must be at least 1")));
            }
        }
        // Sizes far beyond `paper`'s are refused before anything is allocated: a typo, or a hostile
        // weights file, would otherwise abort the process on an allocation of hundreds of GB.
        let max = [
            ("cnn_depth", self.cnn_depth, 256),
            ("deter", self.deter, 2048),
            ("stoch", self.stoch, 2048),
            ("rssm_hidden", self.rssm_hidden, 2048),
            ("head_units", self.head_units, 2048),
            ("horizon", self.horizon, 1000),
            ("batch", self.batch, 4096),
            ("seq_len", self.seq_len, 10_000),
            ("action_repeat", self.action_repeat, 1000),
            ("race_steps", self.race_steps as usize, 1_000_000),
        ];
        for (name, v, most) in max {
            if v > most {
                return Err(ConfigError::Invalid(format!(
                    "{name} must be at most {most} (got {v})"
                )));
            }
        }
        if !(1..=self.batch).contains(&self.grad_shards) {
            return Err(ConfigError::Invalid(format!(
                "grad_shards must be between 1 and batch ({}) (got {})",
                self.batch, self.grad_shards
            )));
        }
        if self.value_target_every > 0 && !self.train_steps.is_multiple_of(self.value_target_every)
        {
            return Err(ConfigError::Invalid(format!(
                "value_target_every ({}) must divide train_steps ({}) or be 0 (off): a checkpoint between races must fall on a refresh of the target copy",
                self.value_target_every, self.train_steps
            )));
        }
        if self.horizon < 2 {
            return Err(ConfigError::Invalid(
                "horizon must be at least 2 (λ-returns need a bootstrap step)".into(),
            ));
        }
        if self.prefill_races == 0 {
            return Err(ConfigError::Invalid(
                "prefill_races must be at least 1 (training needs data)".into(),
            ));
        }
        if self.seq_len > self.agent_steps() + 1 {
            return Err(ConfigError::Invalid(format!(
                "seq_len {} is longer than a race ({} agent steps + the first frame)",
                self.seq_len,
                self.agent_steps()
            )));
        }
        for (name, v) in [("gamma", self.gamma), ("lambda", self.lambda)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(ConfigError::Invalid(format!(
                    "{name} must be in [0, 1] (got {v})"
                )));
            }
        }
        for (name, v) in [
            ("model_lr", self.model_lr),
            ("value_lr", self.value_lr),
            ("actor_lr", self.actor_lr),
            ("grad_clip", self.grad_clip),
            ("min_std", self.min_std),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::Invalid(format!(
                    "{name} must be a positive number (got {v})"
                )));
            }
        }
        for (name, v) in [
            ("action_mean_reg", self.action_mean_reg),
            ("actor_entropy", self.actor_entropy),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::Invalid(format!(
                    "{name} must be 0 (off) or a positive number (got {v})"
                )));
            }
        }
        Ok(())
    }
}
