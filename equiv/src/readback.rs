//! Reading RTL back: GHDL (VHDL to Verilog), then one yosys process for a batch of files,
//! writing one ASCII AIGER file with a symbol table per design.

use crate::ToolError;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use synth::{parse_aiger, Aig};

/// The language of an RTL file.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Hdl {
    /// Verilog (`.v`).
    Verilog,
    /// VHDL-2008 (`.vhd`, `.vhdl`).
    Vhdl,
}

impl Hdl {
    /// The language of a file, from its extension.
    pub fn of_path(path: &Path) -> Option<Hdl> {
        match path.extension()?.to_str()? {
            "v" => Some(Hdl::Verilog),
            "vhd" | "vhdl" => Some(Hdl::Vhdl),
            _ => None,
        }
    }

    /// `verilog` or `vhdl`.
    pub fn as_str(self) -> &'static str {
        match self {
            Hdl::Verilog => "verilog",
            Hdl::Vhdl => "vhdl",
        }
    }

    /// The `hdlgen` target that writes this language.
    pub fn target(self) -> hdl_gen::Target {
        match self {
            Hdl::Verilog => hdl_gen::Target::Verilog,
            Hdl::Vhdl => hdl_gen::Target::Vhdl,
        }
    }
}

/// One bit of a port, as the AIGER symbol table names an input or output.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct PortBit {
    /// Port name as the RTL spells it (GHDL writes VHDL names in lower case).
    pub port: String,
    /// Bit index, 0 = least significant.
    pub bit: usize,
}

/// A design read back into an And-Inverter Graph.
#[derive(Clone, Debug)]
pub struct ReadBack {
    /// The RTL file.
    pub file: String,
    /// Its language.
    pub hdl: Hdl,
    /// The circuit: inputs and outputs in port order, one latch per register bit.
    pub aig: Aig,
    /// The port bit of every AIGER input (file order), from the symbol table.
    pub inputs: Vec<PortBit>,
    /// The port bit of every AIGER output (file order).
    pub outputs: Vec<PortBit>,
}

/// A scratch folder, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Result<Scratch, ToolError> {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let thread = format!("{:?}", std::thread::current().id());
        let tag: String = thread.chars().filter(|c| c.is_ascii_digit()).collect();
        let dir =
            std::env::temp_dir().join(format!("dcs-equiv-{}-{nanos}-{tag}", std::process::id()));
        std::fs::create_dir_all(&dir).map_err(|source| ToolError::Io {
            path: dir.display().to_string(),
            source,
        })?;
        Ok(Scratch(dir))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn run(tool: &'static str, package: &'static str, cmd: &mut Command) -> Result<Output, ToolError> {
    cmd.output().map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => ToolError::Missing { tool, package },
        _ => ToolError::Io {
            path: tool.to_string(),
            source: e,
        },
    })
}

fn log_of(o: &Output) -> String {
    let mut s = String::from_utf8_lossy(&o.stderr).into_owned();
    s.push_str(&String::from_utf8_lossy(&o.stdout));
    let lines: Vec<&str> = s.lines().filter(|l| !l.trim().is_empty()).collect();
    let tail = lines.len().saturating_sub(20);
    lines.get(tail..).unwrap_or_default().join("\n")
}

/// VHDL to Verilog with `ghdl --synth` (top entity found by GHDL).
fn ghdl(file: &Path, out: &Path, work: &Path) -> Result<(), ToolError> {
    let o = run(
        "ghdl",
        "ghdl",
        Command::new("ghdl")
            .args(["--synth", "--std=08", "--out=verilog"])
            .arg(file)
            .arg("-e")
            .current_dir(work),
    )?;
    if !o.status.success() {
        return Err(ToolError::Failed {
            tool: "ghdl",
            file: file.display().to_string(),
            log: log_of(&o),
        });
    }
    std::fs::write(out, &o.stdout).map_err(|source| ToolError::Io {
        path: out.display().to_string(),
        source,
    })
}

/// The yosys commands that read design `k` (`d<k>.v` in the scratch folder, where yosys
/// runs: no path needs quoting) and write `d<k>.aag` with a symbol table (`i3 tick`,
/// `o0 x[2]`). The symbols, not `-map`, name the ports: yosys' map file leaves out outputs
/// driven by constants. `memory` maps the ROMs of `hdlgen --verilog-lowering composed`
/// (arrays written by `initial` blocks) to logic; without memories it does nothing.
/// `-nordff` keeps it from merging a register that feeds a ROM's address into a
/// synchronous read port (the seq gather ROMs are read at the state registers): that
/// would trade the state register for a copy of it, and the registers would no longer be
/// the state outputs one for one.
/// `techmap` lowers every cell to gates (`simplemap` left the composed walks' variable part
/// selects, `$shiftx`, which `aigmap` does not take), and `setundef -zero` gives the ROM
/// reads past the last entry (addresses the walks never form) the value 0 instead of `x`
/// (with `-undriven`, the padding bits of the ROM rows too).
fn script_for(k: usize) -> String {
    format!(
        "design -reset\nread_verilog d{k}.v\nhierarchy -auto-top\nproc\nmemory -nordff\nflatten\n\
         dffunmap\ntechmap\nsetundef -undriven -zero\naigmap\nwrite_aiger -ascii -symbols d{k}.aag\n"
    )
}

/// The address space yosys may take, in MB. Mapping large ROMs to logic (`memory`) grows
/// with entries × read ports: a composed seq design with a 9,472-link table took yosys to
/// 18 GB before it was stopped. Under the cap it fails instead (exit 2, "the tools failed"),
/// and the machine stays usable; the shipped and test designs read back within 1 GB.
pub const YOSYS_MEMORY_MB: u64 = 4096;

/// `prlimit`'s path, when installed (util-linux).
fn prlimit() -> Option<PathBuf> {
    ["/usr/bin/prlimit", "/bin/prlimit"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.exists())
}

/// True when `tool` is a file in one of `PATH`'s folders.
fn on_path(tool: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join(tool).is_file()))
}

fn yosys(script: &str, path: &Path, work: &Path) -> Result<Output, ToolError> {
    std::fs::write(path, script).map_err(|source| ToolError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let mut cmd = match prlimit() {
        // (prlimit itself would report a missing yosys as a failure, not as NotFound.)
        Some(p) if on_path("yosys") => {
            let mut c = Command::new(p);
            c.arg(format!("--as={}", YOSYS_MEMORY_MB << 20))
                .arg("--")
                .arg("yosys");
            c
        }
        _ => Command::new("yosys"),
    };
    run(
        "yosys",
        "yosys",
        cmd.arg("-q").arg("-s").arg(path).current_dir(work),
    )
}

/// The log of a failed yosys run, with the memory cap named when it was the cause.
fn yosys_log(o: &Output) -> String {
    let log = log_of(o);
    if log.contains("bad_alloc") || log.contains("out of memory") {
        format!(
            "{log}\n(yosys ran out of its {YOSYS_MEMORY_MB} MB address-space limit: large \
             ROMs, such as `hdlgen --verilog-lowering composed` block tables, map to a mux over \
             every entry per read; check such designs with their testbenches instead)"
        )
    } else {
        log
    }
}

/// A port bit from an AIGER symbol as yosys writes it: `name[bit]`, or `name` for a
/// one-bit port.
fn port_bit(sym: Option<&str>, file: &str, what: &str, k: usize) -> Result<PortBit, ToolError> {
    let sym = sym.ok_or_else(|| ToolError::BadOutput {
        file: file.to_string(),
        detail: format!("AIGER {what} {k} has no symbol"),
    })?;
    let sym = sym.trim_start_matches('\\');
    if let Some(open) = sym.rfind('[').filter(|_| sym.ends_with(']')) {
        if let Ok(bit) = sym[open + 1..sym.len() - 1].parse::<usize>() {
            return Ok(PortBit {
                port: sym[..open].to_string(),
                bit,
            });
        }
    }
    Ok(PortBit {
        port: sym.to_string(),
        bit: 0,
    })
}

struct Job {
    k: usize,
    file: PathBuf,
    hdl: Hdl,
    source: PathBuf,
    aag: PathBuf,
}

fn finish(job: &Job) -> Result<ReadBack, ToolError> {
    let name = job.file.display().to_string();
    let read = |p: &Path| {
        std::fs::read(p).map_err(|source| ToolError::Io {
            path: p.display().to_string(),
            source,
        })
    };
    let aag = read(&job.aag)?;
    let aig = parse_aiger(&name, &aag).map_err(|e| ToolError::BadOutput {
        file: name.clone(),
        detail: e.to_string(),
    })?;
    let inputs = aig
        .inputs()
        .iter()
        .enumerate()
        .map(|(k, i)| port_bit(i.name.as_deref(), &name, "input", k))
        .collect::<Result<Vec<_>, _>>()?;
    let outputs = aig
        .outputs()
        .iter()
        .enumerate()
        .map(|(k, o)| port_bit(o.name.as_deref(), &name, "output", k))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ReadBack {
        file: job.file.display().to_string(),
        hdl: job.hdl,
        aig,
        inputs,
        outputs,
    })
}

/// Read RTL files back into AIGER circuits: GHDL for VHDL files (two at a time), then one
/// yosys process for the whole batch (when it fails, each file again alone, so that every
/// file gets its own diagnosis). One result per file, in order.
pub fn read_back(files: &[PathBuf]) -> Vec<Result<ReadBack, ToolError>> {
    let scratch = match Scratch::new() {
        Ok(s) => s,
        Err(e) => {
            let msg = e.to_string();
            return files
                .iter()
                .map(|f| {
                    Err(ToolError::BadOutput {
                        file: f.display().to_string(),
                        detail: msg.clone(),
                    })
                })
                .collect();
        }
    };
    let work = scratch.0.as_path();
    // Classify and make every path absolute (the tools run in the scratch folder).
    let mut jobs: Vec<Result<Job, ToolError>> = files
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let hdl = Hdl::of_path(f).ok_or_else(|| ToolError::Unsupported {
                file: f.display().to_string(),
            })?;
            let abs = std::fs::canonicalize(f).map_err(|source| ToolError::Io {
                path: f.display().to_string(),
                source,
            })?;
            let verilog = work.join(format!("d{k}.v"));
            if hdl == Hdl::Verilog {
                std::fs::copy(&abs, &verilog).map_err(|source| ToolError::Io {
                    path: f.display().to_string(),
                    source,
                })?;
            }
            Ok(Job {
                k,
                file: f.clone(),
                hdl,
                source: abs,
                aag: work.join(format!("d{k}.aag")),
            })
        })
        .collect();
    // VHDL to Verilog, on two threads.
    let vhdl: Vec<usize> = jobs
        .iter()
        .enumerate()
        .filter(|(_, j)| matches!(j, Ok(j) if j.hdl == Hdl::Vhdl))
        .map(|(k, _)| k)
        .collect();
    let converted: Vec<(usize, Result<(), ToolError>)> = std::thread::scope(|s| {
        let jobs = &jobs;
        let handles: Vec<_> = (0..2)
            .map(|t| {
                let mine: Vec<usize> = vhdl.iter().copied().skip(t).step_by(2).collect();
                s.spawn(move || {
                    mine.into_iter()
                        .filter_map(|k| {
                            let j = jobs.get(k)?.as_ref().ok()?;
                            Some((k, ghdl(&j.source, &work.join(format!("d{k}.v")), work)))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_default())
            .collect()
    });
    for (k, r) in converted {
        if let Some(slot) = jobs.get_mut(k) {
            match r {
                Ok(_) => {}
                Err(e) => *slot = Err(e),
            }
        }
    }
    // One yosys process for every file that got this far.
    let script: String = jobs
        .iter()
        .filter_map(|j| j.as_ref().ok())
        .map(|j| script_for(j.k))
        .collect();
    let mut batch_ok = false;
    if !script.is_empty() {
        match yosys(&script, &work.join("all.ys"), work) {
            Ok(o) => batch_ok = o.status.success(),
            Err(ToolError::Missing { .. }) => {
                return jobs
                    .into_iter()
                    .map(|j| {
                        j.and(Err::<ReadBack, _>(ToolError::Missing {
                            tool: "yosys",
                            package: "yosys",
                        }))
                    })
                    .collect();
            }
            Err(_) => {}
        }
    }
    jobs.into_iter()
        .enumerate()
        .map(|(k, j)| {
            let j = j?;
            if !batch_ok {
                let o = yosys(&script_for(j.k), &work.join(format!("d{k}.ys")), work)?;
                if !o.status.success() {
                    return Err(ToolError::Failed {
                        tool: "yosys",
                        file: j.file.display().to_string(),
                        log: yosys_log(&o),
                    });
                }
            }
            finish(&j)
        })
        .collect()
}
