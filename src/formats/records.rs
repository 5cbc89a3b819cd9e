//! The records of perinet's append-only run files, `energy.csv` rows and
//! `dump.lammpstrj` frames, checked line by line ([`Records`]): what a
//! resume reads of the bytes a checkpoint vouches for, before it appends
//! to them.

/// What a run file holds, for the checks of its first bytes on resume.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RecordLayout<'a> {
    /// `energy.csv`: the header line `header`
    /// ([`super::energy_csv::header`]), then
    /// one row per line, each starting with its step: row 0 first, steps
    /// increasing.
    EnergyCsv {
        /// The header line the scene's simulation gives, without newline.
        header: &'a str,
    },
    /// The dump (`run.dump_file`): whole frames as
    /// [`super::dump::write_frame`] writes them, of `atoms` atoms each,
    /// steps increasing; each frame may start with `ITEM: TIME` and its
    /// value, the first also with `ITEM: UNITS` and its value.
    Dump {
        /// Atoms of every frame (the scene's nodes).
        atoms: u64,
    },
}

/// What the verified first bytes of a run file hold.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Prefix {
    /// Records: the rows of `energy.csv` (row 0 included), the frames of
    /// the dump.
    pub records: u64,
    /// Step of the last record (`None`: no record).
    pub last_step: Option<u64>,
}

/// A checker of a run file's lines: a state machine over the records of
/// a layout, fed the file's lines in order ([`Records::bytes`]).
pub struct Records<'a> {
    layout: RecordLayout<'a>,
    /// Lines read.
    lines: u64,
    /// Line of the current dump frame (0: none begun), and its atoms.
    in_frame: u64,
    /// Lines of the current dump frame's leading items (`ITEM: UNITS`,
    /// `ITEM: TIME` and their values) seen.
    lead: u64,
    /// Which leading items the current frame had: units, time.
    leading: [bool; 2],
    /// Whether the next line is a leading item's value.
    value_next: bool,
    prefix: Prefix,
    error: Option<String>,
}

impl<'a> Records<'a> {
    /// A checker of no lines yet.
    pub fn new(layout: RecordLayout<'a>) -> Records<'a> {
        Records {
            layout,
            lines: 0,
            in_frame: 0,
            lead: 0,
            leading: [false; 2],
            value_next: false,
            prefix: Prefix::default(),
            error: None,
        }
    }

    /// What a record is called.
    fn record(&self) -> &'static str {
        match self.layout {
            RecordLayout::EnergyCsv { .. } => "row",
            RecordLayout::Dump { .. } => "frame",
        }
    }

    /// A record of step `text` (its first field): counted, or the error of
    /// a step that is not a number or not after the last.
    fn step(&mut self, text: &[u8]) {
        let step = std::str::from_utf8(text)
            .ok()
            .and_then(|t| t.trim().parse::<u64>().ok());
        let rec = self.record();
        match (step, self.prefix.last_step) {
            (None, _) => {
                self.error = Some(format!(
                    "hold a {rec} (line {}) whose step is not a number",
                    self.lines
                ))
            }
            (Some(s), Some(last)) if s <= last => {
                self.error = Some(format!(
                    "hold a {rec} of step {s} (line {}) after one of step {last}",
                    self.lines
                ))
            }
            (Some(s), None) if rec == "row" && s != 0 => {
                self.error = Some(format!("begin with a row of step {s}, not of step 0"))
            }
            (Some(s), _) => {
                self.prefix.records += 1;
                self.prefix.last_step = Some(s);
            }
        }
    }

    /// The next line `line` as read, its newline included (none: the
    /// bytes end inside it), starting at byte `at`. After an error, lines
    /// are not looked at.
    pub fn bytes(&mut self, line: &[u8], at: u64) {
        if self.error.is_some() {
            return;
        }
        match line.strip_suffix(b"\n") {
            Some(l) => self.line(l),
            None => {
                self.error = Some(format!(
                    "end inside a line (at byte {at}), not after a whole {}",
                    self.record()
                ))
            }
        }
    }

    /// The next line (without its newline).
    fn line(&mut self, l: &[u8]) {
        self.lines += 1;
        let at = self.lines;
        match self.layout {
            RecordLayout::EnergyCsv { header } => {
                if at == 1 {
                    if l != header.as_bytes() {
                        self.error = Some(
                            "do not begin with the header line of this scene's energy.csv".into(),
                        );
                    }
                } else {
                    let first = l.split(|&b| b == b',').next().unwrap_or_default();
                    self.step(first);
                }
            }
            RecordLayout::Dump { atoms } => {
                self.in_frame += 1;
                if self.in_frame == self.lead + 1 && self.leading_item(l) {
                    self.lead += 2;
                    self.value_next = true;
                    return;
                }
                if std::mem::take(&mut self.value_next) {
                    return;
                }
                let k = self.in_frame - self.lead;
                let want: Option<&[u8]> = match k {
                    1 => Some(b"ITEM: TIMESTEP"),
                    3 => Some(b"ITEM: NUMBER OF ATOMS"),
                    5 => Some(b"ITEM: BOX BOUNDS"),
                    9 => Some(b"ITEM: ATOMS"),
                    _ => None,
                };
                if let Some(w) = want.filter(|w| !l.starts_with(w)) {
                    self.error = Some(format!(
                        "hold line {at}, line {k} of a frame, that is not `{}`",
                        String::from_utf8_lossy(w)
                    ));
                } else if k == 2 {
                    self.step(l);
                } else if k == 4 && l != atoms.to_string().as_bytes() {
                    self.error = Some(format!(
                        "hold a frame of `{}` atoms (line {at}); the scene has {atoms}",
                        String::from_utf8_lossy(&l[..l.len().min(40)])
                    ));
                } else if k == 9 + atoms {
                    self.in_frame = 0;
                    self.lead = 0;
                    self.leading = [false; 2];
                }
            }
        }
    }

    /// Whether `l`, at the start of a dump frame, is a leading item it may
    /// have (each once; `ITEM: UNITS` in the first frame only); marks it
    /// seen.
    fn leading_item(&mut self, l: &[u8]) -> bool {
        let k = match l {
            b"ITEM: UNITS" if self.prefix.records == 0 => 0,
            b"ITEM: TIME" => 1,
            _ => return false,
        };
        !std::mem::replace(&mut self.leading[k], true)
    }

    /// The records read, or why the lines are not whole records.
    pub fn finish(mut self) -> std::result::Result<Prefix, String> {
        if self.error.is_none() {
            match self.layout {
                RecordLayout::EnergyCsv { .. } if self.prefix.records == 0 => {
                    self.error = Some(
                        "do not hold the header line and the row of step 0 (every run's energy.csv does)"
                            .into(),
                    )
                }
                RecordLayout::Dump { .. } if self.in_frame != 0 => {
                    self.error = Some(format!(
                        "end inside a frame (after its line {}), not after a whole frame",
                        self.in_frame
                    ))
                }
                _ => {}
            }
        }
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.prefix),
        }
    }
}
