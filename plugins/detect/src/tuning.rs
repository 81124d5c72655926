//! Every tuned constant of detection in one place, each with where it
//! came from and how the benchmark moves with it. The benchmark is the
//! real set and the synthetic set together:
//! `detect-eval ../shared/data target/synth` after
//! `detect-eval synth target/synth --count 300 --seed 1`
//! (docs/benchmarks.md, "Detection on pictures it was not tuned on").
//! Constants whose comment names only the real set were chosen before the
//! synthetic set existed; their sensitivity over it is still to measure
//! (issue 14). A second synthetic set (`--seed 2`) checks the choices
//! made on seed 1; where a constant was chosen on both seeds (the
//! headlamp vote's, the eighth and ninth sessions' in docs/benchmarks.md),
//! its comment or its benchmark section says so.

/// Stiffness of CPD's motion field (λ). With the width of its Gaussian
/// kernel ([`CPD_BETA`], wheelbases), the start σ ([`CPD_SIGMA0`],
/// wheelbases), the share of image points taken for clutter
/// ([`CPD_OUTLIERS`]) and the EM iterations ([`CPD_ITERATIONS`]): chosen
/// on the real set alone when registration was written (commit 6b2537c,
/// docs/benchmarks.md "Detection"): after the height and lean search the
/// shape is close, so the motion is kept stiff and local; with the
/// tangent weighting a line is not pulled onto a strong edge that crosses
/// it. λ over the real set and both synthetic seeds
/// (2026-12-22, with [`CPD_REACH`], one run each) at 10 / 20 / 40: every
/// target met 175 / 183 / 172 of 279 (seed 1) and 150 / 154 / 158 of 253
/// (seed 2), roofs 164 / 169 / 160 and 142 / 143 / 144, belts 172 / 177 /
/// 174 and 163 / 166 / 169, both wheels 253 / 253 / 250 and 225 / 225 /
/// 226, key points 1.09 / 1.07 / 1.21 and 1.26 / 1.13 / 1.18 % L,
/// negatives rejected on seed 2 45 / 45 / 46 of 47; the real set the same
/// but for its key points (1.60 / 1.76 / 1.70). 20 is best on seed 1 and
/// between the others on seed 2. β, σ₀ and the outlier share are swept
/// below; the iterations have not been swept over the synthetic sets.
pub const CPD_LAMBDA: f64 = 20.0;

/// See [`CPD_LAMBDA`]. At 0.2 / 0.3 / 0.45 (2026-12-22, eleventh session,
/// with the roof and belt-end steps, one run each): every target met 178
/// / 193 / 182 of 279 (seed 1) and 161 / 162 / 166 of 253 (seed 2), roofs
/// 174 / 179 / 162 and 154 / 155 / 153, belts 169 / 177 / 172 and 162 /
/// 167 / 169, both wheels 251 / 253 / 250 and 225 / 225 / 226; the real
/// set 2 / 3 / 3 of 6 with every line target (key points 1.68 / 1.76 /
/// 1.45 % L). 0.3 is best on seed 1 and the real set; 0.45 gains 4 on
/// seed 2 and loses 11 on seed 1.
pub const CPD_BETA: f64 = 0.3;

/// See [`CPD_LAMBDA`]. At 0.015 / 0.03 / 0.06 (2026-12-22, eleventh
/// session, as [`CPD_BETA`]'s runs): every target met 187 / 193 / 189 of
/// 279 (seed 1) and 161 / 162 / 162 of 253 (seed 2), roofs 175 / 179 /
/// 176 and 152 / 155 / 156, belts 179 / 177 / 177 and 165 / 167 / 169,
/// both wheels 251 / 253 / 253 and 222 / 225 / 226, negatives rejected
/// 21 / 21 / 20 of 21 and 44 / 45 / 45 of 47; the real set 3 of 6 at each
/// (key points 1.46 / 1.76 / 1.35 % L). Flat within a few pictures.
pub const CPD_SIGMA0: f64 = 0.03;

/// See [`CPD_LAMBDA`]. At 0.4 / 0.6 / 0.8 (2026-12-22, eleventh
/// session, with `SILL_CLEAR` still 0.025, one run each): every target
/// met 191 / 193 / 185 of 279 (seed 1) and 160 / 162 / 165 of 253 (seed
/// 2), roofs 177 / 179 / 173 and 156 / 155 / 158, rockers 198 / 198 / 193
/// and 172 / 173 / 176, both wheels 252 / 253 / 254 and 226 / 225 / 225,
/// negatives rejected on seed 2 45 / 45 / 44 of 47; the real set 3 of 6
/// at each. Kept: 0.8 gains 3 on seed 2 and loses 8 on seed 1.
pub const CPD_OUTLIERS: f64 = 0.6;

/// See [`CPD_LAMBDA`].
pub const CPD_ITERATIONS: usize = 30;

/// How far from the template, after the height search, an edge point may
/// lie and still take part in registration (CPD), in wheelbases. Before
/// (no limit), a car in front of trees or a street was drawn up into
/// the foliage: CPD's σ grew with the clutter and the template followed
/// the bulk of the edges (seed 1's sedan 0067, key points 10.7 → 2.0 % L
/// at 0.08). Over the real set and both synthetic seeds (2026-12-22,
/// commit 88d5458, one run each; `RESTYLE_DETECT_CPD_REACH` overrides it
/// for such runs) at none / 0.12 / 0.10 / 0.08 / 0.06: every target met
/// 162 / 170 / 173 / 183 / 172 of 279 (seed 1) and 143 / 153 / 154 / 154
/// / 156 of 253 (seed 2); roofs 158 / 163 / 162 / 169 / 156 and 139 / 147
/// / 145 / 143 / 142 of 230 and 207, belts 167 / 176 / 176 / 177 / 176
/// and 145 / 166 / 168 / 166 / 168, rockers 178 / 187 / 190 / 198 / 198
/// and 156 / 165 / 168 / 173 / 180; both wheels within the targets 249 /
/// 251 / 252 / 253 / 251 and 224 / 225 / 226 / 225 / 225 (the facing
/// follows the coverage); key points 1.39 / 1.16 / 1.18 / 1.07 / 1.03 and
/// 1.63 / 1.31 / 1.24 / 1.13 / 1.14 % L. The real set: roofs 4 → 3 of 5
/// (the cartoon sketch's, 1.41 → 1.75 % L at 0.08) and belts 3 → 4 of 6
/// at every limit. Negatives rejected 21 / 20 / 21 / 21 / 21 of 21 and 46
/// → 45 of 47 at every limit (a motorcycle placed on decoy 0101, 0.16 →
/// 0.39). The confidence's ROC AUC fell, 0.76 → 0.63 (seed 1) and 0.81 →
/// 0.67 (seed 2) at 0.08: most of the wrong detections that became right
/// were the ones a low coverage gave away. 0.08 is the best on seed 1,
/// where it was chosen, and within the spread of its neighbours on seed 2.
pub const CPD_REACH: f64 = 0.08;

/// Share of a circle's circumference that must vote for it to be a wheel
/// candidate (`hough::circles`), and the share each wheel of a pair needs
/// ([`WHEEL_SUPPORT`]; a square corner draws less than a third of a
/// circle). They were 0.25 and 0.3 while every sharp edge was drawn twice
/// (the edge detector's scale seam, fixed 2026-12-17), which doubled the
/// votes of sharp outlines; with one edge per outline they are about 0.6
/// of that. Over the real set and synthetic seeds 1 and 2 (commit after
/// 5868e86, one run each) at 0.25/0.3, 0.2/0.24 and 0.15/0.18: both wheels
/// within the targets 5/6, 5/6, 5/6 (the orchard photo's rear tyre is
/// grown onto grass at each), seed 1 175 / 177 / 179 of 279, seed 2
/// 155 / 157 / 158 of 253; all targets seed 1 85 / 85 / 86, seed 2
/// 66 / 67 / 67; negatives rejected 17/21 and 42/47 at each. Seed 2 is
/// held out, and it agrees.
pub const CIRCLE_SUPPORT: f64 = 0.15;

/// See [`CIRCLE_SUPPORT`].
pub const WHEEL_SUPPORT: f64 = 0.18;

/// ε of the log-brightness edges used first on a dark picture.
pub const LOG_EPSILON: f32 = 0.1;

/// Mean brightness (0..1) below which a picture counts as dark (log
/// edges first; a brighter picture gets them as a second try when plain
/// edges find no wheel pair). Over the real set and synthetic seed 1
/// (2026-12-17, commit 289bd2c) at 0.2 / 0.3 / 0.4: both wheels within the
/// targets 172 / 170 / 166 of 279, all targets 68 / 66 / 64; the real set
/// the same at each. 0.2 is not adopted on a gain of 2 pictures of one
/// set, unchecked on seed 2.
pub const DARK: f32 = 0.3;

/// On log-brightness edges, merged pieces shorter than this fraction of
/// the anchor's length (the wheelbase) are left out of registration and
/// selection. Those edges amplify texture — foliage, grass — into short
/// pieces everywhere, which pulled the template into the trees of the
/// orchard photo; body lines run for a good part of the wheelbase.
/// Chosen on that one photo, and the line means over the evaluation set
/// swing with it (docs/benchmarks.md: with linking, 0.06–0.20 gave roof
/// means of 1.05–1.76 % of length); plain edges keep every piece, since a
/// sketch's strokes are short. Over the real set and synthetic seed 1
/// together (2026-12-17, commit a3fd62c) at 0.05 / 0.1 / 0.2: both wheels
/// within the targets 168 / 170 / 169 of 279, roof / belt / rocker within
/// 1.5 % 98 / 97 / 97, 102 / 106 / 103, 133 / 136 / 132 of 230, swaps 49
/// / 43 / 47; the real set's belt 4 / 5 / 4 and rocker 5 / 4 / 4 of 6.
pub const TEXTURE_PIECE: f64 = 0.1;

/// Pieces of different chains whose ends are at most this far apart (px at
/// the working width) may be linked into one ([`crate::quadric::link`]).
/// Over the real set and both synthetic seeds (2026-12-22, with
/// [`CPD_REACH`], one run each) at 3 / 6 / 10 px: every target met 184 /
/// 183 / 181 of 279 (seed 1) and 150 / 154 / 151 of 253 (seed 2), roofs
/// 169 / 169 / 167 and 142 / 143 / 141, belts 177 / 177 / 176 and 164 /
/// 166 / 166, both wheels 254 / 253 / 253 and 224 / 225 / 226, key points
/// 1.10 / 1.07 / 1.13 and 1.14 / 1.13 / 1.27 % L; the real set the same at
/// each (key points 1.76 / 1.76 / 1.79). Flat.
pub const LINK_GAP: f64 = 6.0;
/// … if they continue each other's direction within this angle (radians,
/// about 30°). On the evaluation set (docs/benchmarks.md) gaps of 4–10 px
/// and angles of 0.5–0.7 rad gave about the same lines; 0.3 rad linked too
/// little to mend the orchard photo's roof. The angle has not been swept
/// over the synthetic sets.
pub const LINK_TURN: f64 = 0.5;

/// A template curve with less of its length on image edges than this is
/// reported as not found instead of returned. Over the real set and
/// synthetic seed 1 (2026-12-17, commit 289bd2c) at 0.1 / 0.2 / 0.3: both
/// wheels within the targets 170 at each, roof / belt / rocker within
/// 1.5 % 98 / 97 / 97, 106 / 106 / 104, 136 / 136 / 135 of 230, key points
/// 6.65 / 6.71 / 6.86 % L; the real set the same at each.
pub const MIN_CURVE_COVERAGE: f64 = 0.2;

/// How far (× the curve's chord) a found curve's end may move onto the key
/// point it shares with other found curves ([`crate::assemble::snap_joints`]), so ends
/// fitted a few per cent of a line apart meet while a curve that ends
/// somewhere else (a rocker stopping short of its arch) is not dragged.
/// Chosen over the six car images of ../shared/data (`detect-eval`, a
/// temporary switch): at 0 / 0.05 / 0.1 / 0.2, 6 / 22 / 29 / 35 pairs of
/// curve ends meet, roof mean 1.19 / 1.14 / 1.28 / 1.32 % of length,
/// rocker 1.00 / 1.04 / 1.04 / 1.04 %, belt 0.89 % throughout; key points
/// unchanged (they are the ends' mean already).
pub const JOINT_SNAP: f64 = 0.05;

/// Largest over smallest tyre radius of one car: a side view shows both at
/// one size, a view 15° off (the orchard photo) about 10 % apart. Over the
/// real set and synthetic seed 1 (2026-12-17, commit a3fd62c) at 1.05 /
/// 1.1 / 1.2: both wheels within the targets 168 / 170 / 169 of 279,
/// belt 107 / 106 / 106 and rocker 137 / 136 / 136 of 230, swaps 42 / 43 /
/// 44; the real set keeps all six wheels at 1.05 and 1.1 and loses one at
/// 1.2 (5 of 6).
pub(crate) const TYRE_RATIO: f64 = 1.1;

/// Height of a wheel arch's top above the wheel centre, in tyre radii:
/// the template below it is not stretched ([`crate::height::stretch`]).
pub(crate) const ARCH_TOP: f64 = 1.25;

/// Edge blur per enlargement factor for pictures smaller than the working
/// width (`detect::upscaled_edges`): the fine scale's σ is at least this
/// × the factor, the coarse one twice that. On the 68 synthetic pictures
/// under 400 px (seed 1; `detect-eval target/synth --group small`, with a
/// temporary switch) 0 / 0.3 / 0.5 / 0.7 found both wheels within the
/// targets on 25 / 41 / 38 / 31 %, roof within 1.5 % on 28 / 47 / 36 /
/// 50 %, belt 21 / 40 / 47 / 43 %, rocker 26 / 38 / 48 / 45 %, key-point
/// median 5.9 / 5.6 / 11.7 / 12.3 % of the length; the real set's
/// summary was the same at 0, 0.3 and 0.5 (its cut-outs are 200–256 px).
pub const UPSCALE_BLUR: f32 = 0.3;

/// A wheel pair needs at least this many edge pixels, × the smaller tyre
/// radius, beyond each wheel ([`crate::hough::overhangs`]): the body's
/// overhang. Without it the rounded corners of a suitcase and of a warning
/// sign (openclipart pictures never used for tuning) were taken for wheels
/// with confidence 0.61 and 0.58. Over the benchmark (real set, synthetic
/// seed 1, and 14 held-out openclipart vehicles with 2 non-vehicles) the
/// chosen pairs of the real set's cars have 3.9–166 radii of it, those of
/// the three non-vehicles (suitcase, sign, gas cylinder) 0; at 0 / 0.5 / 1
/// / 2 the synthetic set finds both wheels within the targets on 46 % at
/// each, the real set is unchanged, and the held-out non-vehicles are
/// rejected 0 / 2 / 2 / 2 of 2. The box starts 1.3 radii out (past an
/// arch); started at 1.6 radii it lost big-wheeled cartoons and SUVs.
pub const OVERHANG_EDGES: f64 = 1.0;

/// Below this lead of the best template's confidence over the next one's,
/// `meta.template_uncertain` says the choice is close. The real set's
/// leads are 0.008–0.026 between car and pickup (docs/detect.md), where the
/// choice flips under small changes of the picture (`--perturb`). Not a
/// tuned value: a line above those. Over the synthetic sets (2026-12-22,
/// eleventh session; each picture's margin from `detect-eval --images`,
/// and which template meets more line targets from runs with each forced
/// by temporary code) it flags 181 of 229 car pictures (seed 1) and 162 of
/// 203 (seed 2); the other template would have met more targets on 26 and
/// 28 of the flagged, and on 1 and 5 of the rest. At 0.02: 102 and 89
/// flagged (16 and 16 better the other way), 11 and 17 missed; at 0.1
/// nearly all flagged. The warning is seldom wrong when it is absent, and
/// it is present on most pictures: margins are small between the two car
/// templates, whichever is right.
pub const TEMPLATE_MARGIN: f64 = 0.05;

/// How much the share of a placement's lines found on edges lowers its
/// chamfer distance when the two facings are weighed
/// ([`crate::place::Fit::facing_cost`]; the costs of every wheeled
/// template are summed per facing, so the templates vote). Over the
/// pictures whose wheels were found (a trace of both placements' chamfer
/// and coverage written by temporary code, not in the repo, and weighed
/// offline; `detect-eval`'s swap count reproduces the chosen value's
/// result, docs/benchmarks.md), wrong facings at 0 / 0.5 / 1 / 2:
/// synthetic seed 1 46 / 35 / 59 / 89 of 250, seed 2 (held out, not used
/// to choose) 35 / 38 / 55 / 90 of 220, real set 1 / 0 / 0 / 3 of 6. The
/// cue before — the highest edges' side of the wheelbase's middle, then
/// coverage — had 88, 85 and 0; the chamfer distance per template alone
/// 52, 40 and 1.
pub const FACING_COVERAGE: f64 = 0.5;

/// A vehicle with axles between its wheel pair faces the end whose wheel
/// stands farther from its neighbour, when that gap is more than this ×
/// the other end's (`detect::axle_vote`): a lorry's, fire truck's or
/// tri-axle coach's front axle is alone under the cab, the rest bunched
/// at the rear (a twin-steer 8x4's front pair, 1.9 m apart, is still
/// wider than its 1.35 m rear tandem). Value and sweep: see
/// docs/benchmarks.md, "Axles tell a lorry's front".
pub const AXLE_GAP_RATIO: f64 = 1.2;

/// Three axles whose two gaps are within this ratio of each other are one
/// bunched group (a lorry's rear tridem, a tandem and its lift axle), so
/// the pair they were found as lacks its front axle, which may stand much
/// farther off under the cab (`hough::outer_axles`). The synthetic lorries'
/// rear axles are 0.24–0.3 wheelbases apart (ratio up to 1.25); a real
/// 8x4's rear tandem is 1.35 m and the gap ahead of it 3–4 m (ratio over
/// 2). At 1.25, 1.5 and 2 the three sets gave identical results (seed 1
/// wheels 249 of 279, seed 2 222 of 253, real 6 of 6; 2026-12-22). See
/// docs/benchmarks.md, "A lorry's cab axle, a tyre that stands out, the
/// belt at the windows".
pub const AXLE_GROUP_EVEN: f64 = 1.5;

/// When the two facings' summed costs differ by less than this (relative),
/// the templates' roof-top cue decides instead (`detect::facing`). The
/// real set's cartoon saloon, nearly symmetric, differs by 0.014 and
/// swapped front and rear in 3 of 11 `--perturb` variants on costs alone
/// (never with the roof-top cue). Over the same trace as
/// [`FACING_COVERAGE`], wrong facings at 0 / 0.01 / 0.02 / 0.03 / 0.05:
/// seed 1 35 / 34 / 39 / 43 / 47 of 250, seed 2 38 / 39 / 41 / 45 / 51 of
/// 220, real set 0 at each.
pub const FACING_TIE: f64 = 0.02;

/// How far below the line through the tyres' lowest points (in tyre
/// radii) an edge still counts as the product's
/// ([`crate::anchor::AnchorFound::above_ground`]): the tyres' own
/// bottoms, blurred or in perspective, reach a little below it; a ground
/// shadow's far edge lies further down. Not chosen on a picture: a
/// quarter radius was the first value tried. Without the filter (on a
/// first version of the 2026-12-17 edge fix) the rocker line was within 1.5 % on 123 of 230
/// (seed 1) and 102 of 207 (seed 2) pictures, with it 132 and 113. At
/// 0.1 / 0.25 / 0.6 (circle support still 0.25/0.3): rocker 128 / 128 /
/// 115 and 108 / 107 / 99, all targets 84 / 85 / 80 and 67 / 66 / 64,
/// both wheels 174 / 175 / 171 and 154 / 155 / 151; the real set the same
/// at each.
pub const BELOW_GROUND: f64 = 0.25;

/// Edge points nearer a found wheel's centre than this many of its tyre
/// radii are the tyre's outline (and what lies inside it): left out of
/// registration, tracing and the chamfer distance for templates that
/// draw nothing there (the car templates; not the motorcycle's, whose
/// fork and swingarm start at the wheels). On tyres the car template's
/// arches slid down the flanks during registration and dragged the
/// rocker onto the ground shadow (SUVs and pickups, whose body sits
/// above the axles), and on a decoy the arches were "found" on the
/// tyres themselves. Over the real set and both synthetic seeds
/// (2026-12-18, with the glasshouse stretch; `RESTYLE_DETECT_TYRE_EDGE`
/// overrides it for such runs) at none / 1.0 / 1.05 / 1.1: pictures with
/// every target met 127 / 136 / 140 / 141 of 279 (seed 1) and 114 / 124 /
/// 122 / 122 of 253 (seed 2), rockers 159 / 181 / 177 / 172 and 137 / 150
/// / 154 / 151; the real set's roofs 3 / 3 / 4 / 3 of 5 and key points
/// 1.48 / 1.45 / 1.46 / 1.74 % L; negatives rejected 20 / 20 / 21 / 21
/// of 21 (seed 1), 46 of 47 throughout. 1.05 keeps the real set's best
/// figures and ties 1.1 on seed 1; a tyre's antialiased outline reaches
/// past 1.0.
pub const TYRE_EDGE: f64 = 1.05;

/// A tyre candidate is dropped when a smaller one within this ratio of
/// its radius has clearly more lower-half support (under [`TYRE_WEAKER`]
/// of it): around a tyre on grass the profile ripples, and the largest
/// ripple was taken for the tyre (the orchard photo's rear tyre 21.9 %
/// too large after the 2026-12-17 edge fix). At 1.0 (rule off) / 1.15 /
/// 1.3, both wheels within the targets: real set 5 / 6 / 4 of 6, seed 1
/// 179 / 183 / 189 of 279, seed 2 (held out) 158 / 160 / 163 of 253; all
/// targets 86 / 88 / 90 and 67 / 68 / 70. 1.3 loses two real photos.
pub const TYRE_NEAR: f64 = 1.15;

/// See [`TYRE_NEAR`]: how much weaker the larger candidate must be. Not
/// swept; the first value tried.
pub const TYRE_WEAKER: f64 = 0.8;

// The five constants below were chosen on 2026-12-18 over the real set
// and synthetic seed 1, with seed 2 held out to check them, all after the
// generator's sports and pickup roofs were given a length (both sets made
// again). Baseline (2d15b40's detector): both wheels within the targets on
// 182 of 279 (seed 1) and 163 of 253 (seed 2) pictures, the real set 6 of
// 6; 38 and 43 of the failures a tyre radius over 10 % off, most of them
// 17 % too large (the arch, or a ground shadow's lower edge, taken for the
// tyre). Each step below adds to the one before.

/// The tyre is searched from this share of the radius the Hough found:
/// the circle found may be the arch (1.08-1.2 tyre radii on the synthetic
/// cars), and a dark tyre on its own shadow shows less outline than the
/// arch above it. Growing only outward (0.95) kept the arch. At 0.95 / 0.7
/// both wheels within the targets: seed 1 182 / 199 of 279, seed 2 163 /
/// 181 of 253, the real set 6 of 6 at each; failures by radius 38 / 19
/// and 43 / 25. With all five constants as they are, 0.8 instead of 0.7:
/// 203 / 205 and 182 / 183. Largest first, the tyre still wins over the
/// rim inside it.
pub const TYRE_BELOW: f64 = 0.7;

/// Degrees either side of straight down that are not a tyre's flank:
/// there the tyre meets the ground and its shadow. See
/// [`TYRE_FLANK_SHARE`]. Leaving that sector out of the support
/// altogether (at 0.95 search) won 5 and 6 pictures but grew the orchard
/// photo's rear tyre onto the grass (radius 6 → 14 % off): the bottom is
/// kept in the support, and only the flank share asked of it.
pub const TYRE_FLANK: f64 = 25.0;

/// A tyre candidate's support on its flanks ([`TYRE_FLANK`]) must be at
/// least this share of its support over the whole lower sector (both per
/// unit of arc, so a ring seen all round has about 1): a ground shadow's
/// straight lower edge under a tyre touches only the bottom of a circle.
/// At 0 / 0.5 (with [`TYRE_BELOW`] 0.7): both wheels 199 / 200 and 181 /
/// 182, radius failures 19 / 17 and 25 / 24, the real set unchanged. Not
/// swept further.
pub const TYRE_FLANK_SHARE: f64 = 0.5;

/// Most a vehicle's silhouette rises above its wheel centres, in
/// wheelbases, on a plain background. From published dimensions, not a
/// picture: a car stands about 0.5 wheelbase above them, a double-decker
/// bus 0.7, a box lorry 1.1, a motorcycle with its rider 1.2; twice the
/// tallest allows for a roof load or a tight crop. A lamp or a sign on two
/// round feet rises 3-5. Off / on: negatives rejected 17 / 20 of 21 on
/// seed 1 and 42 / 44 of 47 on seed 2, every vehicle figure unchanged;
/// the rises measured are in docs/benchmarks.md. Since the twelfth
/// session the rise compares 3×3 means (noise on a plain backdrop read
/// as the object up to the picture's top); no negative changed.
pub const MAX_RISE: f64 = 2.0;

/// Longest a vehicle is, in wheelbases (outer axles), on a plain
/// background (`silhouette`'s tests).
pub const MAX_LENGTH: f64 = f64::INFINITY;

/// The circle Hough's accumulator cell, as an angle (radians): a vote
/// lands r × (its direction's error) from the true centre, so beyond
/// `2 px / HOUGH_CELL_ANGLE` of radius the cell grows with r (a line
/// drawing 256 px wide, enlarged six times, lost its 220-px wheels to a
/// fixed 2-px cell). At 0 / 0.01 / 0.02 / 0.03: both wheels 200 / 200 /
/// 205 / 203 of 279 and 182 / 182 / 183 / 180 of 253, all targets 91 /
/// 91 / 95 / 94 and 69 / 69 / 70 / 68; the real set the same but for 0.03
/// (one belt line more within 1.5 %).
pub const HOUGH_CELL_ANGLE: f64 = 0.02;

/// Edges must stand this many times above the picture's gradient noise,
/// its median gradient per scale ([`crate::edges`]); a seed threshold
/// below that is raised to it, the extension threshold with it. A low-light
/// photo (−1.7 to −2.9 EV with sensor noise) goes to log-brightness edges,
/// which lift the noise to a carpet of edges: rings of noise outgrew the
/// tyre (radius errors of 30-130 %). A clean picture's median gradient is
/// near 0 (0.0000-0.0124 on the real set's drawings and studio photos,
/// threshold 0.1), so the rule leaves it alone; the real orchard photo's
/// grass, in log brightness, is 0.30 / 0.37. Chosen on 2026-12-18 over the
/// real set and seed 1, seed 2 held out. At 0 (off) / 2 / 3, both wheels
/// within the targets: seed 1 205 / 212 / 212 of 279, seed 2 183 / 190 /
/// 193 of 253, the real set 6 / 6 / 5 of 6 (3 grows the orchard photo's
/// tyres 24 % too large; its rocker line is 3.5 % off at 2, 0.6 % at 0).
/// No picture within the targets at 0 falls out of them at 2 or 3. At 4,
/// tried on seed 2's low-light pictures and the real set only: low light
/// 13 / 20 / 22 / 21 of 35 at 0 / 2 / 3 / 4, and the orchard photo lost.
/// On pure pixel noise 2 caps the density of noise edges (about 18 % of
/// the pixels, whatever the noise's strength) rather than clearing it; 3
/// leaves 1.7 %, 4 almost none (the edges unit test's picture). A floor
/// that tells grass from sensor noise would allow 3 or 4.
pub const NOISE_EDGE: f32 = 2.0;

/// The shortest wheelbase a wheel pair may have, as a share of the
/// picture's width: a side view is framed around the product, and smaller
/// pairs are its details (lamps, holes, handles) or a castor pair under a
/// cabinet. From the first photos used (the real set's wheelbases are
/// 0.47-0.64 of the width), not swept then; measured on 2026-12-18 (with
/// [`NOISE_EDGE`] 2): the synthetic generator frames 12 of seed 1's 279
/// vehicles and 9 of seed 2's 253 tighter than 0.3 (down to 0.24), and
/// most of them were found by nothing. At 0.3 / 0.25 / 0.2, both wheels
/// within the targets: seed 1 212 / 216 / 216, seed 2 190 / 192 / 193,
/// the real set 6 / 6 / 6; but negatives rejected 20 / 19 / 19 of 21 and
/// 44 / 42 / 41 of 47: boxes on two castors, a cut-out and line drawings,
/// are taken at once. Kept at 0.3 until something tells those apart; the
/// object's length over its wheelbase on a plain background did not (a
/// trial on 2026-12-18: lorries measured up to 2.84, a castor box 3.37,
/// and an outline drawing shows no silhouette at all). Again on
/// 2026-12-18 (after the lamp vote), with [`MIN_WHEEL_RADIUS`] and the
/// Hough's smallest radius: 0.25 / 0.03 / 0.02 gains 3 and 2 pictures and
/// takes 2 decoys of seed 2; 0.2 / 0.02 / 0.014 reaches 91 % and 90 %
/// with 4 decoys more and the orchard photo lost (docs/benchmarks.md,
/// "Looser framing priors").
pub const MIN_WHEELBASE: f64 = 0.3;

/// The smallest mean wheel radius of a pair, as a share of the picture's
/// width (the real set's tyres are 5-8 % of it, rims down to 3.3 %).
/// Measured on 2026-12-18: at 0.02 (with the wheelbase at 0.2, 0.25 or
/// 0.3) the real orchard photo's wheels are taken at a smaller pair, the
/// tyre radius 20 % off; the synthetic sets were not run.
pub const MIN_WHEEL_RADIUS: f64 = 0.03;

/// A curve is traced again between the ends of its neighbours at its two
/// key points (`place::rejoin`) when those neighbours cover at least this
/// share of their length with edges and its own ends are more than
/// [`JOINT_MISS`] (frame units: wheelbases) from theirs (for the curves
/// whose template sets `meet_neighbours`: the car templates' rocker). The
/// rocker's shadow runs 0.06–0.08 wheelbases below it. JOINT_MISS 0.03 /
/// 0.015: seed 1 the same to the picture (rockers 153 of 230, all
/// targets 117), seed 2 rockers 125 / 126 of 207, all targets 93 / 94;
/// the real set the same. JOINT_COVERAGE 0.5 / 0.3: rockers 153 / 156
/// (seed 1), 125 / 130 (seed 2), belts 136 / 135 and 109 / 109, all
/// targets 117 / 117 and 93 / 94, wheels the same in number, the real set
/// the same (docs/benchmarks.md, "Curves traced between their
/// neighbours").
pub const JOINT_COVERAGE: f64 = 0.3;

/// See [`JOINT_COVERAGE`].
pub const JOINT_MISS: f64 = 0.03;

/// A horizontal line between two others ends at the corner where the
/// picture's edge turns off it (`place::to_corners`): it is traced
/// along its registered curve continued by CORNER_REACH (frame units:
/// wheelbases) at both ends, the trace is cut at a gap longer than
/// CORNER_GAP, and near each end the sharpest turn between chords
/// CORNER_ARM long either side is its end where it turns by at least
/// CORNER_TURN degrees. REACH: an estate's roof runs about 0.3
/// wheelbases past a hatchback's; ARM: longer than a traced edge's
/// pixel steps, shorter than a windshield; GAP: a few stations.
/// Measured 2026-12-21 (one run each of `detect-eval ../shared/data
/// target/synth target/synth2`, roofs within 1.5 % L seed 1 / seed 2 /
/// real, key points median % L, all targets seed 1 / seed 2):
/// - TURN 6: roofs 155 / 135 / 4 of 5, key points 2.91 / 3.27 / 1.46,
///   all 149 / 126;
/// - TURN 10 (shipped), REACH 0.35: roofs 157 / 139 / 4, key points
///   1.95 / 2.26 / 1.66, all 150 / 131;
/// - TURN 15: roofs 153 / 138 / 3, key points 1.89 / 2.07 / 1.23, all
///   147 / 129;
/// - REACH 0.25: roofs 159 / 144 / 4, key points 2.05 / 2.64 / 1.46,
///   all 149 / 131 (shorter reach keeps fewer estate roofs' ends);
/// - without the step (a3ec419): roofs 143 / 124 / 4, key points 2.50 /
///   2.97 / 1.23, all 140 / 122.
///
/// ARM and GAP were not swept.
pub const CORNER_REACH: f64 = 0.35;
/// See [`CORNER_REACH`].
pub const CORNER_GAP: f64 = 0.02;
/// See [`CORNER_REACH`].
pub const CORNER_ARM: f64 = 0.03;
/// See [`CORNER_REACH`].
pub const CORNER_TURN: f64 = 10.0;

/// How much darker (a share of the rim's brightness) the ring just
/// outside a wheel circle must be than the ring just inside it for the
/// circle to be a light rim in dark rubber ([`crate::tyres::rim_to_tyre`]),
/// and how steep (the same share, over a fifth of a rim radius) the
/// brightness rise at the rubber's end. Chosen on the true circles of
/// synthetic seed 1 and the real set, before any detection run: taking
/// each wheel's true rim as the circle, 0.4 / 0.15 grow 402 of 430 painted
/// rims, 55 of 56 flat ones and 11 of 12 real ones to within 10 % of their
/// tyre (3 painted ones too small, the rest left alone), and take no true
/// tyre circle for a rim (0 of 570); absolute thresholds of 0.1 / 0.04
/// grew 389, 49 and 10. Line drawings are left alone (their tyres are not
/// darker than their rims). Detection runs: docs/benchmarks.md, "A rim in
/// dark rubber".
pub const RIM_DARKER: f64 = 0.4;

/// See [`RIM_DARKER`].
pub const RUBBER_END: f64 = 0.15;

/// The least width and height, in pixels, of a picture detection looks
/// at ([`crate::detect::detect_any`]); a smaller one gets a warning and
/// no curves. At 16 px a wheel of [`MIN_WHEEL_RADIUS`] is a pixel across,
/// so nothing smaller can show two; and enlarging a few pixels to the
/// working width blurred by [`UPSCALE_BLUR`] × the factor took 140 s (1 × 1
/// px), 71 s (2 × 2) and 13 s (8 × 8) in a debug build. The smallest
/// pictures of the benchmark are 82 × 42 (synthetic) and 200 × 66 (real),
/// so no benchmark picture meets it.
pub const MIN_SIDE: u32 = 16;

/// The least lower-half support of a tyre candidate, per unit of arc (a
/// ring seen all round has about 1; [`crate::tyres`]). Candidates must
/// also reach 0.3 of the wheel's best ring; a wheel's outline at the size
/// of its partner's candidate needs only this floor
/// ([`crate::tyres::tyres_of`]): on small pictures enlarged (80-400 px
/// wide), the Hough took both rims and one tyre's faint lower edge fell
/// under the relative bar, so the rims made the pair (radius failures
/// 9 of 10 and 14 of 19 on such pictures, with [`NOISE_EDGE`] 2). The
/// floor is the first value used, not swept; for the partner, tried on
/// 2026-12-18 at 0.1 / 0.25 (off before): both wheels within the targets
/// seed 1 212 → 214 / 215 of 279, seed 2 (held out) 190 → 193 / 192 of
/// 253, the real set 6 of 6 at each; at 0.1 four pictures within the
/// targets fell out of them (a weak ring round a tyre in foliage taken as
/// a partner), at 0.25 one.
pub const TYRE_FLOOR: f64 = 0.25;

/// A tyre candidate larger than the largest sharp one is dropped unless
/// it is sharp too: its lower-half support at least this many times the
/// mean support 6–9 px away on its quieter side ([`crate::tyres`]). A tyre's
/// outline is one sharp ring, while a blurred ground shadow or wheel well
/// around it makes a broad hump whose top also passes for a peak (a
/// synthetic estate's tyres grown 126 % too large). Where no ring is
/// sharp (a tyre in grass), the candidates stay as they were: asked of
/// every candidate, the rule left the orchard photo's tyres none. Off /
/// 1.5 / 2 / 3, both wheels within the targets: seed 2 222 / 222 / 224 /
/// 226 of 253, seed 1 249 of 279 and the real set 6 of 6 at each; seed 2
/// belts 143 / 143 / 143 / 142 (2026-12-22, with the belt step). 3 looks
/// better still; 2 was kept, the value the full tests had run on. See
/// docs/benchmarks.md, "A lorry's cab axle, a tyre that stands out, the
/// belt at the windows".
pub const TYRE_PROMINENCE: f64 = 2.0;

/// The red-lamp facing cue ([`crate::facing::lamp_vote`]): a pixel is red
/// when its red channel is at least `LAMP_FLOOR` (of 1) and `LAMP_RED` of
/// it above both other channels; an end votes with at least `LAMP_MIN`
/// wheelbases² of red and `LAMP_RATIO` times the other end's, unless the
/// body between the wheels is at least `LAMP_PAINT` as densely red.
/// Chosen before any detection run, on the true wheels of seed 1 and the
/// real set. `detect-eval` prints the vote on the true wheels per set
/// ("the red-lamp vote on the true wheels"): on 133 of 285 vehicles, 132
/// of them right (the one wrong, a lorry with a red cab, is outvoted by
/// its axles); on seed 2, held out, on 130 of 253, 129 right. The
/// sensitivity below is a prototype's (the same regions, on the pictures
/// at their own size; not in the repo). Sensitivity on seed 1:
/// LAMP_MIN 0.0003 / 0.0005 / 0.001 votes right 132 / 132 / 126;
/// LAMP_RATIO 2 / 3 / 5: 133 / 132 / 131; LAMP_PAINT 0.3 / 0.5 / 0.8: 131
/// / 132 / 132 right with 1 / 1 / 2 wrong (seed 2: 3 / 3 / 4 wrong).
/// Without the paint rule 7 wrong: fire engines, red cabs, a red car.
pub const LAMP_RED: f32 = 0.45;

/// See [`LAMP_RED`].
pub const LAMP_FLOOR: f32 = 40.0 / 255.0;

/// See [`LAMP_RED`].
pub const LAMP_MIN: f64 = 0.0005;

/// See [`LAMP_RED`].
pub const LAMP_RATIO: f64 = 3.0;

/// See [`LAMP_RED`].
pub const LAMP_PAINT: f64 = 0.5;

/// The headlamp facing cue ([`crate::facing::headlamp_vote`], heard only
/// where the red lamp is silent): a pixel is pale when its darkest channel
/// is at least `HEADLAMP_GREY` of its brightest and its brightness at
/// least `HEADLAMP_BRIGHTER` times and `HEADLAMP_STEP` above the paint's
/// (the median colour between the wheels); a patch of them counts when at
/// least `HEADLAMP_SET` of a ring `HEADLAMP_MARGIN` wheelbases around its
/// box lies within `HEADLAMP_NEAR` (summed channels) of the paint, the
/// wheel masked out to `HEADLAMP_TYRE` tyre radii; below mid-grey paint
/// the tolerance shrinks with the paint's brightness, down to
/// `HEADLAMP_DARK` of it (dark paint is near every shadow). The end and the vote's
/// amounts are the red lamp's ([`LAMP_MIN`], [`LAMP_RATIO`]). First values
/// by reasoning (a clear lamp is near-white, set in paint); `HEADLAMP_SET`
/// chosen among 0 / 0.1 / 0.3 / 0.5 on the cue's tally on the true wheels
/// (`detect-eval DIRS --cues`) of seed 1, seed 2 and the real set together
/// (2026-12-18), so seed 2 is not held out for it. Votes where the red
/// lamp is silent, right of all, seed 1 / seed 2 / real (the whole vote in
/// brackets):
/// - shipped: 31/33 (97/100), 20/21 (86/87), 1/1;
/// - SET 0 (no ring test): 41/44, 30/31, 1/1 — sky between leaves and a
///   highlight counted; SET 0.2 / 0.4 / 0.5: 32/34, 22/23 / 28/30, 18/18 /
///   25/27, 18/18, 0/0; MARGIN 0.005 / 0.02: 22/24, 15/15 / 35/37, 21/22;
/// - GREY 0.7 / 0.9: 30/33, 19/20 / 7/8, 5/7 (a lamp of 235, 235, 210 is
///   0.89 grey; at 0.9 only noise votes); BRIGHTER 1.2 / 1.6: 32/34, 22/23
///   / 29/31, 19/20; STEP 0 / 0.1: 30/32, 19/20 / 26/27, 18/18; NEAR 0.15
///   / 0.35: 27/28, 17/17 / 33/35, 25/26.
///
/// Those rows had an absolute ring tolerance; their wrong votes are a
/// 93-px estate, a 218-px sports car in low light, a fire truck and a
/// lorry in low light (whose axles outrank it). Then the real orchard
/// photo, tone-mapped (`--perturb`), swapped: its dark blue paint (luma
/// 0.04) was "near" every shadow, so grass seen under the bed passed for a
/// lamp set in the paint. With the tolerance scaled (floor `HEADLAMP_DARK`
/// 0.2 / 0.4 / none): alone 25/25 / 28/29 / 31/33 (seed 1), 16/16 / 19/19
/// / 20/21 (seed 2), 1/1 on the real set at each; the orchard's
/// tone-mapped copy is right at 0.2 and 0.4. Shipped: 0.2, no wrong vote
/// on any set. Detection runs: docs/benchmarks.md, "A headlamp at the
/// front".
pub const HEADLAMP_GREY: f32 = 0.8;

/// See [`HEADLAMP_GREY`].
pub const HEADLAMP_BRIGHTER: f32 = 1.4;

/// See [`HEADLAMP_GREY`].
pub const HEADLAMP_STEP: f32 = 0.05;

/// See [`HEADLAMP_GREY`].
pub const HEADLAMP_NEAR: f32 = 0.25;

/// See [`HEADLAMP_GREY`].
pub const HEADLAMP_SET: f32 = 0.3;

/// See [`HEADLAMP_GREY`].
pub const HEADLAMP_MARGIN: f64 = 0.01;

/// See [`HEADLAMP_GREY`].
pub const HEADLAMP_TYRE: f64 = 1.15;

/// See [`HEADLAMP_GREY`].
pub const HEADLAMP_DARK: f32 = 0.2;

/// How near (relative) a template's key point must lie to its tyre's
/// outline, at the template's tyre radius, to be placed on the found tyre
/// instead (`detect::conclude`): the motorcycle template's tips are its
/// tyres' ends, and its fork and swingarm start on them. Not tuned: a
/// tolerance for a template author's rounding (the motorcycle's points
/// lie within 0.6 % of it; the car templates' nearest, the arch tops and
/// rocker ends, 14 % and more outside).
pub const ON_TYRE: f64 = 0.03;

/// A belt (a line held below another, `place::to_sill`) is traced again
/// above its first trace, from its gap below the roof down to this far
/// (wheelbases) above the first trace, clear of the edge it already
/// holds. At 0.015 / 0.025 (the first value tried) / 0.04 (2026-12-22,
/// eleventh session, one run each, with the roof and belt-end steps):
/// belts within 1.5 % L 179 / 177 / 173 of 230 (seed 1) and 169 / 167 /
/// 159 of 207 (seed 2), the real set 5 / 4 / 4 of 6 (the orchard photo
/// changes template at 0.015, its belt 10.4 → 0.7 % L); every target 194
/// / 193 / 190 and 164 / 162 / 155; nothing else moved. 0.015 is best on
/// all three; lower values were not tried.
pub const SILL_CLEAR: f64 = 0.015;

/// The share of the first trace's coverage the higher run must have to
/// be the belt instead (`place::to_sill`). The first value tried; at 0.4
/// / 0.6 / 0.8 belts within 1.5 % L were 162 / 162 / 160 of 230 (seed 1)
/// and 144 / 143 / 139 of 207 (seed 2), the real set 3 of 6 at each
/// (2026-12-22, `TYRE_PROMINENCE` 1.5). See docs/benchmarks.md, "A
/// lorry's cab axle, a tyre that stands out, the belt at the windows".
pub const SILL_SHARE: f64 = 0.6;

/// A line that is the top of the outline (`topmost`, the car templates'
/// roofs) is traced again from this far (wheelbases) above its first
/// trace up to its reach (`place::to_top`): clear of the edge the trace
/// holds and of the other side of a drawn stroke. The first value tried.
/// Roofs within 1.5 % L at 0.004 / 0.008 / 0.015: 179 / 179 / 179 of
/// 230 (seed 1), 155 / 155 / 155 of 207 (seed 2), the real set 4 of 5 at
/// each (2026-12-22, eleventh session; without the step 169, 143, 3 of
/// 5). The car templates' reach (`topmost`) at 0.03 / 0.05 / 0.08: 173 /
/// 179 / 176 and 147 / 155 / 156, the real set 4 of 5 at each. See
/// docs/benchmarks.md, "The roof is the outline's top".
pub const TOP_GAP: f64 = 0.008;

/// The share of the first trace's coverage the trace above it must have
/// to be the line instead (`place::to_top`). The first value tried, the
/// same rule as [`SILL_SHARE`]. Roofs within 1.5 % L at 0.5 / 0.7 / 0.9:
/// 178 / 179 / 179 of 230 (seed 1), 157 / 155 / 154 of 207 (seed 2), the
/// real set 4 of 5 at each (2026-12-22, eleventh session): flat.
pub const TOP_SHARE: f64 = 0.7;

/// The height search prefers frames whose roof (the template's `topmost`
/// curves between the axles) lies within this many wheelbases of the
/// silhouette's top on a plain background (`height::RoofHold`). Measured
/// over the synthetic sets' car pictures with a plain background, the
/// silhouette's top (`silhouette::Rise::roof`, within [`RISE_RANGE`]) is
/// within 0.03 wheelbases of the truth's on 187 of 193 and within 0.06 on
/// 189 (2026-12-22, twelfth session; the other four are noisy pictures
/// read 0.13–0.57 too high). Every target met at
/// 0.04 / 0.06 / 0.1 (one run each, `RISE_SLACK` 1.5): 197 / 196 / 195 of
/// 279 (seed 1) and 169 / 170 / 170 of 253 (seed 2), roofs 185 / 184 /
/// 185 and 161 / 161 / 161, belts 185 / 186 / 183 and 174 / 175 / 175,
/// the real set 3 of 6 at each (none of its pictures changed). Flat; the
/// middle kept. Before the rule: 194 and 164, roofs 179 and 155. See
/// docs/benchmarks.md, "The roof at the silhouette's top".
pub const RISE_TOL: f64 = 0.06;

/// The silhouette's rise above the wheel centres (wheelbases) that can be
/// a car's roof: below, the silhouette stopped short (paint or a line
/// drawing's inside the colour of the backdrop: 22 of the synthetic sets'
/// 215 plain-background car pictures read 0.09–0.18); above, it took
/// something else (noise). Not tuned: the lowest sports cars' roofs are about
/// 0.28 wheelbases above their wheel centres, tall vans' and
/// double-deckers' about 0.7.
pub const RISE_RANGE: [f64; 2] = [0.25, 1.0];

/// How much of the wheelbase a row of the silhouette must span, from its
/// first differing column to its last, to be the roof's
/// (`silhouette::Rise::roof`). Not tuned on pictures: a pickup's cab roof
/// spans about 0.3 of its wheelbase between the axles, a car's roof and
/// glasshouse more, a pole or a mast behind it a few per cent. At 0.4
/// the pickups' silhouette tops read 0.05–0.15 wheelbases low (12 of the
/// 16 farther than 0.06 from the truth); counting differing columns
/// instead of their span (20 % of them) stopped at the belt where the
/// side windows are the backdrop's colour (a dark cartoon in a dark
/// studio).
pub const ROOF_SPAN: f64 = 0.25;

/// ... where the cheapest such frame costs at most this many times the
/// cheapest of all (`height::RoofHold`). At 1.25 / 1.5 / 2.0 (an earlier
/// version of the rule: columns counted, not spanned, no 3×3 mean,
/// `RISE_TOL` 0.04; 2026-12-22, one run each): every target 193 / 194 /
/// 194 of 279 (seed 1) and 170 at each of 253 (seed 2), roofs 181 / 183 /
/// 183 and 162 at each, the real set unchanged. Not swept again with the
/// shipped rule. Traced on nine pictures, the agreeing frame's cost over
/// the cheapest was 1.0–1.3 where the rule mended the roof, 1.1–3.6 where
/// the silhouette's top was far above it (a pole, heavy noise; hence
/// [`RISE_RANGE`]'s cap).
pub const RISE_SLACK: f64 = 1.5;

/// A line held below another that was not found where it was placed is
/// looked for again between the gap under the line above and as far below
/// the placed line as that is below the line above
/// (`place::sill_of_missing`); the run found there is the line where it
/// covers at least this share of its stations. Chosen before any run (twice
/// the share under which a line is not found, [`MIN_CURVE_COVERAGE`]).
/// At 0.25 / 0.4 / 0.6 every count was the same: belts within 1.5 % L 167
/// of 230 (seed 1) and 145 of 207 (seed 2), the real set 3 of 6
/// (2026-12-22, ninth session); the runs found there cover 0.9–1.
pub const SILL_FOUND: f64 = 0.4;

/// The belt's ends at the glass (`glass::to_glass_ends`): each end of a
/// line held below another is continued up to `GLASS_REACH` wheelbases
/// along its end chord, traced in a band `GLASS_BAND` wheelbases either
/// side, and runs on while the picture `GLASS_SIDE` wheelbases (at least
/// 2 px) above and below it looks like the glass and paint at the line's
/// middle: nearer its own side's colour than the other's, and within
/// `GLASS_MATCH` of the two sides' difference. Where the sides differ by
/// less than `GLASS_CONTRAST` (a line drawing), or the picture
/// `GLASS_HIGH` wheelbases above the line's middle is not within
/// `GLASS_MATCH` of just above it (a line under a reflection band, not
/// under the glass), the line is left as traced.
///
/// REACH covers a bus's windows, which run on up to half a wheelbase past
/// the hatchback template's belt; SIDE is 6–10 px at the working width,
/// clear of an edge's blur; BAND, CONTRAST and HIGH were the first values
/// tried and not swept. SIDE 0.006 instead of 0.012 gave the same line
/// counts and worse key points (medians 1.47 / 1.79 % L against 1.39 /
/// 1.70 on seeds 1 / 2). Without the HIGH test, belts within 1.5 % L were
/// 161 / 138 against 162 / 144 (lines under a reflection band ran on to
/// the car's ends). Edges alone where the colours do not differ (line
/// drawings) gave key points 1.37 / 1.53 but belts 167 / 143 against 167 /
/// 145 (2026-12-22, ninth session, docs/benchmarks.md "The belt runs to
/// the glass's ends").
pub const GLASS_REACH: f64 = 0.6;
/// See [`GLASS_REACH`].
pub const GLASS_BAND: f64 = 0.02;
/// See [`GLASS_REACH`].
pub const GLASS_SIDE: f64 = 0.012;
/// See [`GLASS_REACH`] (RGB distance, colours in 0..1).
pub const GLASS_CONTRAST: f32 = 0.08;
/// See [`GLASS_REACH`].
pub const GLASS_HIGH: f64 = 0.035;
/// See [`GLASS_REACH`]. At 0.3 / 0.5 / 0.7: belts within 1.5 % L 167 / 167
/// / 167 (seed 1) and 145 / 145 / 144 (seed 2), key point medians 1.47 /
/// 1.39 / 1.37 and 1.70 / 1.63 / 1.63 % L, the real set the same at each
/// (2026-12-22). The first value tried.
pub const GLASS_MATCH: f32 = 0.5;
