//! `harness trace --seed S --agents N --actions FILE --csv [--observations-hash] [--flat road|grass]
//! [--observations-dir DIR]`: a race driven by actions from a CSV, one state row per car per step.

use anyhow::{Context, Result, bail};
use arena::race::StartChoice;
use env::{Action, Direction, EnvConfig, Flat, MultiCarRacing, StartOrder};
use sha2::{Digest, Sha256};
use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Track seed (gym-0.17 seeding), passed to the env's reset.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Number of cars, a count: unlike the --agents of race and tournament (agent specs), the cars
    /// here are driven by the rows of --actions.
    #[arg(long, default_value_t = 1)]
    pub agents: usize,
    /// CSV of actions: `car,steer,gas,brake` (one row per car per step) or `steer,gas,brake` (one car).
    #[arg(long)]
    pub actions: PathBuf,
    /// Print CSV rows (the only output format).
    #[arg(long)]
    pub csv: bool,
    /// Append `obs_hash` (SHA-256 of the car's 96×96×3 observation) to each row.
    #[arg(long)]
    pub observations_hash: bool,
    /// Replace the track by an unbounded road or grass surface, one car at the origin (as
    /// env/tests/golden/dynamics.json was recorded).
    #[arg(long, value_enum)]
    pub flat: Option<FlatChoice>,
    /// Write every observation as step{K}_car{C}.png (K = 0 is the reset observation).
    #[arg(long)]
    pub observations_dir: Option<PathBuf>,
    /// Driving direction (fixed: a trace never draws it).
    #[arg(long, value_enum, default_value_t = TraceDirection::Ccw)]
    pub direction: TraceDirection,
    /// Start grid: identity (car i in grid slot i) or random (the env shuffles the slots from
    /// --seed).
    #[arg(long, value_enum, default_value_t = StartChoice::Identity)]
    pub start_order: StartChoice,
}

/// `--flat`: the surface of the calibration setting (`env::Flat`).
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlatChoice {
    Road,
    Grass,
}

/// `--direction` of a trace: fixed, since a trace never draws it.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum TraceDirection {
    Ccw,
    Cw,
}

/// The steps of an actions CSV, read as the race needs them (a file of any length costs one line
/// of memory): `steer,gas,brake` rows drive one car, `car,steer,gas,brake` rows one car each, a
/// step's `agents` rows in any car order. A header row is allowed.
pub struct ActionRows {
    path: PathBuf,
    lines: std::io::Lines<BufReader<File>>,
    lineno: usize,
    agents: usize,
    width: Option<usize>,
    steps: usize,
}

impl ActionRows {
    pub fn open(path: &Path, agents: usize) -> Result<Self> {
        let f =
            File::open(path).with_context(|| format!("reading actions file {}", path.display()))?;
        Ok(Self {
            path: path.to_path_buf(),
            lines: BufReader::new(f).lines(),
            lineno: 0,
            agents,
            width: None,
            steps: 0,
        })
    }

    /// The next data row's numbers, skipping blank lines and a header first line.
    fn row(&mut self) -> Result<Option<Vec<f64>>> {
        for line in self.lines.by_ref() {
            self.lineno += 1;
            let line = line.with_context(|| format!("reading {}", self.path.display()))?;
            let line = line.trim();
            if line.is_empty() {
                continue;
            }
            let parsed: Result<Vec<f64>, _> =
                line.split(',').map(|f| f.trim().parse::<f64>()).collect();
            match parsed {
                Ok(v) => {
                    let width = *self.width.get_or_insert(v.len());
                    if v.len() != width {
                        bail!(
                            "{}:{}: {} fields, the first row has {width}",
                            self.path.display(),
                            self.lineno,
                            v.len()
                        );
                    }
                    return Ok(Some(v));
                }
                Err(_) if self.lineno == 1 => continue, // header
                Err(_) => bail!(
                    "{}:{}: expected numbers, got `{}`",
                    self.path.display(),
                    self.lineno,
                    line.chars().take(200).collect::<String>()
                ),
            }
        }
        Ok(None)
    }

    /// The next step's actions, one per car; `None` at the end of the file.
    pub fn next_step(&mut self) -> Result<Option<Vec<Action>>> {
        let Some(first) = self.row()? else {
            if self.steps == 0 {
                bail!("{}: no actions", self.path.display());
            }
            return Ok(None);
        };
        self.steps += 1;
        let (agents, s) = (self.agents, self.steps);
        match first.len() {
            3 if agents == 1 => Ok(Some(vec![Action::new(first[0], first[1], first[2])])),
            3 => bail!(
                "{}: `steer,gas,brake` rows drive one car; with --agents {agents} use `car,steer,gas,brake`",
                self.path.display()
            ),
            4 => {
                let mut step = vec![Action::default(); agents];
                let mut seen = vec![false; agents];
                let mut r = first;
                for k in 0..agents {
                    if k > 0 {
                        r = self.row()?.with_context(|| {
                            format!(
                                "{}: step {s} has {k} of its {agents} rows: the rows are not a whole number of steps",
                                self.path.display()
                            )
                        })?;
                    }
                    let car = r[0];
                    if car < 0.0 || car.fract() != 0.0 || car as usize >= agents {
                        bail!(
                            "{}: step {s}: car index {car} is not in 0..{agents}",
                            self.path.display()
                        );
                    }
                    let c = car as usize;
                    if seen[c] {
                        bail!("{}: step {s}: car {c} appears twice", self.path.display());
                    }
                    seen[c] = true;
                    step[c] = Action::new(r[1], r[2], r[3]);
                }
                Ok(Some(step))
            }
            w => bail!(
                "{}: rows need 3 (steer,gas,brake) or 4 (car,steer,gas,brake) fields, got {w}",
                self.path.display()
            ),
        }
    }

    /// Counts the data rows left (after the race ended), reading but not keeping them.
    pub fn remaining_rows(&mut self) -> usize {
        self.lines
            .by_ref()
            .map_while(Result::ok)
            .filter(|l| !l.trim().is_empty())
            .count()
    }
}

pub fn hash_obs(obs: &[u8]) -> String {
    let d = Sha256::digest(obs);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

fn write_obs(dir: &Path, step: u32, obs: &[Vec<u8>]) -> Result<()> {
    for (c, o) in obs.iter().enumerate() {
        let p = dir.join(format!("step{step}_car{c}.png"));
        env::render::raster::write_png(&p, env::OBS_W, env::OBS_H, o)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}

pub fn run(a: Args) -> Result<()> {
    if !a.csv {
        bail!("pass --csv (the trace is printed as CSV)");
    }
    let mut steps = ActionRows::open(&a.actions, if a.flat.is_some() { 1 } else { a.agents })?;
    let mut env = match a.flat {
        Some(surface) => {
            if a.agents != 1 {
                bail!("--flat runs one car; got --agents {}", a.agents);
            }
            MultiCarRacing::new_flat(match surface {
                FlatChoice::Road => Flat::Road,
                FlatChoice::Grass => Flat::Grass,
            })
        }
        None => {
            let config = EnvConfig {
                num_agents: a.agents,
                use_random_direction: false,
                direction: match a.direction {
                    TraceDirection::Ccw => Direction::Ccw,
                    TraceDirection::Cw => Direction::Cw,
                },
                start_order: match a.start_order {
                    StartChoice::Identity => StartOrder::Identity,
                    StartChoice::Random => StartOrder::Random,
                },
                render_observations: a.observations_hash || a.observations_dir.is_some(),
                ..Default::default()
            };
            let mut env = MultiCarRacing::new(config)?;
            let obs = env.reset(Some(a.seed))?;
            if let Some(dir) = &a.observations_dir {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("creating {}", dir.display()))?;
                write_obs(dir, 0, &obs)?;
            }
            env
        }
    };
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let mut header = "step,car,x,y,angle,speed,vx,vy,angvel,omega0,omega1,omega2,omega3,joint0,joint1,reward,total_reward,tiles,terminated,truncated".to_string();
    if a.observations_hash {
        header.push_str(",obs_hash");
    }
    writeln!(out, "{header}")?;
    while let Some(actions) = steps.next_step()? {
        let r = env
            .step(&actions)
            .with_context(|| format!("step {} of {}", steps.steps, a.actions.display()))?;
        let s = env.state();
        for (c, car) in s.cars.iter().enumerate() {
            write!(
                out,
                "{},{c},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                r.info.step,
                car.position[0],
                car.position[1],
                car.angle,
                car.speed,
                car.velocity[0],
                car.velocity[1],
                car.angular_velocity,
                car.wheel_omega[0],
                car.wheel_omega[1],
                car.wheel_omega[2],
                car.wheel_omega[3],
                car.joint_angles[0],
                car.joint_angles[1],
                r.rewards[c],
                car.total_reward,
                car.tiles_visited,
                r.terminated[c],
                r.truncated[c]
            )?;
            if a.observations_hash {
                write!(out, ",{}", hash_obs(&r.observations[c]))?;
            }
            writeln!(out)?;
        }
        if let Some(dir) = &a.observations_dir {
            write_obs(dir, r.info.step, &r.observations)?;
        }
        if r.terminated[0] || r.truncated[0] {
            out.flush()?;
            let left = steps.remaining_rows();
            if left > 0 {
                eprintln!(
                    "trace: the race ended at step {}; the {left} row(s) after it in {} were ignored",
                    r.info.step,
                    a.actions.display()
                );
            }
            break;
        }
    }
    Ok(())
}
