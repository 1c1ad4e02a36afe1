//! The sweep's outputs: Markdown tables that read like the paper's, CSV with
//! one row per cell, JSON with everything.

use super::{variants, Cell, CellStatus, Report};
use crate::render::ModeName;
use crate::render::{Emission, GatherMode, SortMode};
use std::fmt::Write;

/// The paper's figures (AMD Radeon 4850, Phenom II X3 710; 512×512, ε ≈ 1.5 %).
pub const PAPER_TABLE_1A: [(u32, f64, f64); 3] =
    [(64, 1.0, 1.0), (128, 3.0, 5.0), (256, 7.0, 22.0)];
pub const PAPER_TABLE_1B: [(u32, [u32; 4], [u32; 4]); 3] = [
    (64, [9, 6, 5, 4], [52, 40, 32, 26]),
    (128, [2, 1, 0, 0], [24, 18, 15, 12]),
    (256, [0, 0, 0, 0], [15, 11, 8, 4]),
];

impl Report {
    fn machine_line(&self) -> String {
        format!(
            "{}; image {}×{}, pass 2 {}, {} timed frame(s) per cell after {} warm-up",
            self.machine,
            self.config.width,
            self.config.height,
            self.config.pass2.name(),
            self.config.frames,
            self.config.warmup
        )
    }

    fn cell(&self, size: u32, depth: u32, v: (GatherMode, SortMode, Emission)) -> Option<&Cell> {
        self.cells.iter().find(|c| {
            c.size == size && c.depth == depth && c.gather == v.0 && c.sort == v.1 && c.emit == v.2
        })
    }

    /// The measured (sorted, grid) pairs of the paper's sort and emission,
    /// per size and depth, where pass 2 ran staged (its stages timed).
    fn gather_ratio_rows(&self) -> Vec<(&Cell, &Cell)> {
        let measured = |c: &&Cell| c.status == CellStatus::Measured && c.photon_gather_ms > 0.0;
        self.cells
            .iter()
            .filter(measured)
            .filter(|c| c.gather == GatherMode::Sorted)
            .filter_map(|sorted| {
                let v = (GatherMode::Grid, SortMode::Cpu, Emission::Uniform);
                let grid = self.cell(sorted.size, sorted.depth, v).filter(measured)?;
                (sorted.sort == SortMode::Cpu && sorted.emit == Emission::Uniform)
                    .then_some((sorted, grid))
            })
            .collect()
    }

    /// Table 1a, Table 1b, Table 2, and every stage of every cell.
    pub fn markdown(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "{}\n", self.machine_line());
        self.transfer_table(&mut out);
        self.fps_table(&mut out);
        self.gather_ratio_table(&mut out);
        self.cell_table(&mut out);
        out
    }

    /// Table 1a: the round trip and the sorts, beside the paper's.
    fn transfer_table(&self, out: &mut String) {
        let _ = writeln!(out, "Table 1a — transfer and sort (ms)\n");
        let _ = writeln!(
            out,
            "| photon map | download + upload | bytes moved | GB/s | sort (ours) | sort (qsort) | paper: transfer / qsort |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|");
        for r in &self.transfer {
            let paper = PAPER_TABLE_1A
                .iter()
                .find(|p| p.0 == r.size)
                .map_or("—".to_string(), |p| format!("{} / {}", p.1, p.2));
            let _ = writeln!(
                out,
                "| {0}×{0} | {1:.2} ({2:.2} + {3:.2}) | {4} | {5:.2} | {6:.2} | {7:.2} | {8} |",
                r.size,
                r.download_ms + r.upload_ms,
                r.download_ms,
                r.upload_ms,
                r.bytes_moved,
                r.gb_per_s,
                r.sort_ms,
                r.qsort_ms,
                paper
            );
        }
    }

    /// Table 1b: frames per second per variant and depth, beside the paper's.
    fn fps_table(&self, out: &mut String) {
        let depths = &self.config.depths;
        let depth_list = depths
            .iter()
            .map(|d| d.to_string())
            .collect::<Vec<_>>()
            .join("/");
        let _ = writeln!(
            out,
            "\nTable 1b — frames per second for trace depth {depth_list} (\"—\": not run, below 1/{} fps; \"*\": one frame, over the budget; \"×\": past the device's loop limit)\n",
            self.config.budget_s
        );
        let mut header = String::from("| photon map |");
        let mut rule = String::from("|---|");
        let variants = variants(&self.config);
        for &v in &variants {
            let _ = write!(header, " {} |", variant_title(v));
            rule.push_str("---|");
        }
        header.push_str(" paper: simple / improved |");
        rule.push_str("---|");
        let _ = writeln!(out, "{header}\n{rule}");
        let mut sizes: Vec<u32> = self.cells.iter().map(|c| c.size).collect();
        sizes.sort_unstable();
        sizes.dedup();
        for &size in &sizes {
            let _ = write!(out, "| {size}×{size} |");
            for &v in &variants {
                let values: Vec<String> = depths
                    .iter()
                    .map(|&d| self.cell(size, d, v).map_or("—".into(), fps_text))
                    .collect();
                let _ = write!(out, " {} |", values.join(" / "));
            }
            let paper = PAPER_TABLE_1B.iter().find(|p| p.0 == size).map_or(
                "—".to_string(),
                |(_, simple, improved)| {
                    let join = |v: &[u32; 4]| {
                        v.iter()
                            .map(|x| x.to_string())
                            .collect::<Vec<_>>()
                            .join("/")
                    };
                    format!("{} / {}", join(simple), join(improved))
                },
            );
            let _ = writeln!(out, " {paper} |");
        }
    }

    /// Table 2: the sorted-range gather against the grid's.
    fn gather_ratio_table(&self, out: &mut String) {
        let ratio_rows = self.gather_ratio_rows();
        if !ratio_rows.is_empty() {
            let _ = writeln!(
                out,
                "\nTable 2 — pass 2's photon gather alone (the ε-gather stage, ms; CPU sort, uniform emission) and the whole pass\n"
            );
            let _ = writeln!(
                out,
                "| photon map | depth | sorted range | grid | sorted / grid | pass 2: sorted | pass 2: grid | sorted / grid |"
            );
            let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
            for (sorted, grid) in ratio_rows {
                let _ = writeln!(
                    out,
                    "| {0}×{0} | {1} | {2:.1} | {3:.1} | {4:.1}× | {5:.1} | {6:.1} | {7:.1}× |",
                    sorted.size,
                    sorted.depth,
                    sorted.photon_gather_ms,
                    grid.photon_gather_ms,
                    sorted.photon_gather_ms / grid.photon_gather_ms,
                    sorted.gather_ms,
                    grid.gather_ms,
                    sorted.gather_ms / grid.gather_ms
                );
            }
        }
    }

    /// Every stage of every cell.
    fn cell_table(&self, out: &mut String) {
        let _ = writeln!(
            out,
            "\nEvery cell (medians, ms; pass 2 staged: its camera walk + shadow rays + photon gather + resolve)\n"
        );
        let _ = writeln!(
            out,
            "| size | depth | gather | sort | emit | photon pass | download | sort | qsort | upload | GPU sort | pass 2 | readback | frame | fps | visited/query | contributing/query | stored |"
        );
        let _ = writeln!(
            out,
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        for c in &self.cells {
            if matches!(c.status, CellStatus::Skipped | CellStatus::LoopLimit) {
                let _ = writeln!(
                    out,
                    "| {0}×{0} | {1} | {2} | {3} | {4} | — | — | — | — | — | — | — | — | — | {5} | — | — | — |",
                    c.size,
                    c.depth,
                    c.gather,
                    c.sort,
                    c.emit,
                    fps_text(c)
                );
                continue;
            }
            let _ = writeln!(
                out,
                "| {0}×{0} | {1} | {2} | {3} | {4} | {5:.2} | {6:.2} | {7:.2} | {8:.2} | {9:.2} | {10:.2} | {11} | {12:.2} | {13:.1} | {14} | {15:.1} | {16:.1} | {17:.1} % |",
                c.size,
                c.depth,
                c.gather,
                c.sort,
                c.emit,
                c.photon_pass_ms,
                c.download_ms,
                c.sort_ms,
                c.qsort_ms,
                c.upload_ms,
                c.gpu_sort_ms,
                pass2_text(c),
                c.readback_ms,
                c.frame_ms,
                fps_text(c),
                c.visited_per_query,
                c.contributing_per_query,
                100.0 * c.stored_fraction
            );
        }
    }

    /// One row per cell; the machine in a leading comment line.
    pub fn csv(&self) -> String {
        // The header first, as CSV readers take it; the machine is in the
        // device, driver and cpu columns.
        let mut out = String::new();
        out.push_str(
            "size,depth,gather,sort,emit,status,frames,photon_pass_ms,download_ms,sort_ms,qsort_ms,\
             upload_ms,gpu_sort_ms,gather_ms,walk_ms,direct_ms,photon_gather_ms,resolve_ms,readback_ms,frame_ms,fps,visited_per_query,\
             contributing_per_query,stored,stored_fraction,download_bytes,upload_bytes,device,driver,cpu\n",
        );
        let m = &self.machine;
        let quote = |s: &str| format!("\"{}\"", s.replace('"', "'"));
        for c in &self.cells {
            let status = match c.status {
                CellStatus::Measured => "measured",
                CellStatus::OverBudget => "over_budget",
                CellStatus::Skipped => "skipped",
                CellStatus::LoopLimit => "loop_limit",
            };
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.2},{:.2},{},{:.5},{},{},{},{},{}",
                c.size,
                c.depth,
                c.gather,
                c.sort,
                c.emit,
                status,
                c.frames,
                c.photon_pass_ms,
                c.download_ms,
                c.sort_ms,
                c.qsort_ms,
                c.upload_ms,
                c.gpu_sort_ms,
                c.gather_ms,
                c.walk_ms,
                c.direct_ms,
                c.photon_gather_ms,
                c.resolve_ms,
                c.readback_ms,
                c.frame_ms,
                c.fps,
                c.visited_per_query,
                c.contributing_per_query,
                c.stored,
                c.stored_fraction,
                c.download_bytes,
                c.upload_bytes,
                quote(&m.device),
                quote(&m.driver),
                quote(&m.cpu)
            );
        }
        out
    }
}

/// The paper's names for its two methods; the rest by what they are.
fn variant_title((gather, sort, emit): (GatherMode, SortMode, Emission)) -> String {
    match (gather, sort, emit) {
        (GatherMode::Naive, _, Emission::Uniform) => "simple (full scan)".into(),
        (GatherMode::Sorted, SortMode::Cpu, Emission::Uniform) => "improved (sorted range)".into(),
        _ => format!(
            "{}, {} sort, {} emission",
            gather.name(),
            sort.name(),
            emit.name()
        ),
    }
}

/// Pass 2's time and, when it ran staged, its stages: walk + shadow rays +
/// photon gather + resolve.
fn pass2_text(c: &Cell) -> String {
    if c.walk_ms == 0.0 && c.photon_gather_ms == 0.0 {
        return format!("{:.1}", c.gather_ms);
    }
    format!(
        "{:.1} ({:.1} + {:.1} + {:.1} + {:.1})",
        c.gather_ms, c.walk_ms, c.direct_ms, c.photon_gather_ms, c.resolve_ms
    )
}

fn fps_text(c: &Cell) -> String {
    match c.status {
        CellStatus::Skipped => "—".into(),
        CellStatus::LoopLimit => "×".into(),
        CellStatus::OverBudget => format!("{:.2}*", c.fps),
        CellStatus::Measured if c.fps >= 10.0 => format!("{:.0}", c.fps),
        CellStatus::Measured => format!("{:.2}", c.fps),
    }
}
