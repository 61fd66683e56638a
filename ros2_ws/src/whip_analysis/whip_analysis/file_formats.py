"""The file formats that `whip beyond`'s report documents: movement, whip, atlas and more."""

FORMAT_SECTION = [
    '## Movement files', '',
    "A movement file (`whip episode --movement FILE`) is one JSON object: the study's "
    '`initial` (q0i, 4 joint angles in rad, J1..J4), `final` (q0f) and `duration` (D, s) '
    'alone are the 9-parameter movement; two optional fields extend it:', '',
    '- `submovements`: a list of `{"target": [4 angles], "duration": s, "onset": s}`. Each '
    "adds a minimum-jerk step from the previous target (the first's is `final`) to its own, "
    "starting at its onset (from the movement's start): q0(t) = q0i + (q0f - q0i) s(t / D) "
    '+ sum_k (g_k - g_(k-1)) s((t - T_k) / D_k), s the minimum-jerk shape.',
    '- `stiffness_scale`: 2 or more values in [0.25, 4]; Kq(t) = s(t) Kq and Bq(t) = s(t) Bq '
    "(the study's damping ratio kept), s linear between the values, spaced evenly from 0 to "
    'the end of the last submovement, then held. The range keeps Kq positive definite and '
    "within 4x the study's; the plant's instability guard ends any episode that still "
    'diverges.', '',
    "An optional `note` is ignored. A search's log holds the primitive's parameter vector: "
    'the 9 numbers, then per later submovement target(4), duration, onset, then log2 of '
    'each stiffness scale value (`whip reproduce --help` lists the primitives).', '',
    '## Whip files', '',
    'A whip file (`whip episode|reproduce|adapt --whip FILE`, `whip up --whip FILE`) is one '
    'JSON object with any of `node_mass` (kg, per node), `link_length` (m, per link), '
    '`stiffness` and `damping` (N m/rad and N m s/rad, of each hinge after the first), '
    "absolute positive values; the fields it leaves out are the study's (0.012 kg, "
    '0.072 m, 0.242, 0.092). The plant node takes the same values as its parameters '
    '`whip_node_mass`, `whip_link_length`, `whip_stiffness`, `whip_damping` (applied at '
    "configure). Only the plant sees it: the controller's gravity compensation and the "
    "optimiser keep the study's model, as on a robot. An optional `note` is ignored.", '',
    '```json', '{"link_length": 0.0756, "node_mass": 0.0108, "note": "5% longer, 10% lighter"}',
    '```', '',
    '## Repertoire files', '',
    'A repertoire file (`whip adapt --repertoire FILE`; `whip beyond` writes '
    '`repertoire-tN.json` per target) is one JSON object: `repertoire` (format 1), `target`, '
    '`primitive`, `strike` (the parameter vector of the model strike it was built from: '
    '`whip adapt` refuses another), `whips` (the simulated whips the strike misses: `label`, '
    '`factors` of the study whip fields node_mass, link_length, stiffness, damping, and '
    '`strike_l_star`, the strike L* on that whip), `candidates` (the strikes adapted to '
    'them: `whip`, `params`) and `l_star` (per whip, per candidate: the L* the candidate '
    'scores on that whip, 0 for a hit).', '']

STRIKE_FORMAT_SECTION = [
    '## Atlas files', '',
    'An atlas (`whip atlas build`, `whip strike --atlas FILE`; `make atlas` builds the one '
    'installed with whip_strike) is a numpy `.npz` archive: `meta` (a JSON string: '
    '`atlas` format 1, `primitive`, `control_period`, `model_sha256` of the model it was '
    'simulated on, `seed`, `movements`, `space_filling`, `batch`, `complete`, `batches`, '
    '`episodes`, `wall_s` of building, and the grid: `cell` 0.05 m, `extent` 2.5 m, '
    '`passes_per_cell` 4, `pass_radius` 0.075 m, `sample_stride` 5 steps, '
    '`direction_bin_deg` 10); `params` (N x 9, the movements), `origin` (0 space filling, 1 '
    'the search at the edge), `reach` (m, the farthest a scored node got), `unstable`; '
    '`cells` (flat indices (i G + j) G + k of the grid cells with a pass, G = 100, cell i '
    'spanning x in [-2.5 + 0.05 i, -2.5 + 0.05 (i + 1)) m), `cell_movements` (M x 4, the '
    "movements passing nearest the cell's centre, -1 for none) and `cell_distances` (M x 4, "
    'uint16, tenths of a millimetre); `direction_reach` (36 x 18, m) and `direction_elite` '
    '(the movement reaching it) per 10 deg bin of azimuth from -180 deg and elevation from -90 '
    "deg. The format is whip_strike/atlas.py's docstring.", '',
    '## Strike logs', '',
    "A strike log (`whip strike --log FILE`, the `strike` action's `log_name`) is JSON lines: "
    'the settings (`strike` format 1, `target`, `atlas` digest, `backend`, `control_period`, '
    '`duration`, `max_throws`, `planner`), then one line per episode in order (`evaluation`), '
    'each with its `kind`: `simulated` (the planner\'s, on its model: `model` "model", '
    '"identified" or "fit", `whip` factors, `purpose` start, difference, step or identify, '
    '`params`, `l_star`, `hit`, `distance`) or `throw` (on the plant: `throw`, `params`, '
    '`l_star`, `hit`, `closest_node`, `closest_time`, `end_time`, `wall_s`, `planning_s` so '
    'far, `planned_on` (the whip factors it was planned on), `frames` (the whip_state frames '
    'seen: `stamps_ns`, `nodes`; a throw on the in-process plant, deterministic, keeps '
    '`frames_sha256` instead: a resume throws it again and checks the digest) and '
    "`provenance`). A study's finished logs are kept gzipped (NAME.jsonl.gz), and read as "
    'they are.', '']
