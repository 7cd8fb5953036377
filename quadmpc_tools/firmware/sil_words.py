"""The SIL record format shared with firmware/sil/replay.c: 32-bit words in hex (IEEE-754
binary32 bit patterns or integers), and the flight structs written to / read from them in
the order replay.c's header comment documents."""
from __future__ import annotations

import struct

FORMAT_VERSION = 7        # 7: the tracking state (z_pred, backoff) at the memory's end
#: one axis warm start: tag(i) phase(i) n_active(i) active[N + 3](i), for the packaged drop's
#: N = 5 (QMPC_F32_WARM_MAX_ACTIVE; replay.c derives the same from the header)
WARM_ACTIVE = 8
WARM_WORDS = 3 + WARM_ACTIVE
MEMORY_REALS = 21         # p_pred .. d_hat (15), thrust, yaw_ref, yaw_rate_ref, yaw_goal,
                          # yaw_rate_cmd, initialized(i)
TRACK_WORDS = 4           # after the warm starts: z_pred[3] backoff
MEMORY_WORDS = MEMORY_REALS + 3 * WARM_WORDS + TRACK_WORDS
MEMORY_AT = 66            # flight input word of the memory (replay.c)
STATE_AT = MEMORY_AT + MEMORY_WORDS
FLIGHT_N_FIXED = STATE_AT + 21   # flight input words before the polyline points (replay.c)
LIMIT_FIELDS = ("p_min", "p_max", "v_max", "a_min", "a_max", "j_max")
#: scalar config fields after the three boxes, in replay.c's order (yaw_mode is an integer)
CONFIG_FIELDS = ("g", "lookahead", "attitude_gain", "cruise_speed", "speed_floor",
                 "speed_margin", "f_min", "f_max", "omega_max", "rate_lead", "pos_blend",
                 "vel_blend", "acc_blend", "disturbance_gain", "damping_lead_v",
                 "damping_lead_a", "ff_lead_v", "ff_lead_a", "yaw_mode", "yaw_gain",
                 "yaw_min_distance", "yaw_rate_max", "yaw_accel_max")
CONFIG_INTS = {"yaw_mode"}
#: flight memory: vector fields (3 words each), then thrust, the YAW_MEMORY, initialized(i), then
#: warm[x, y, z] (WARM_WORDS each)
MEMORY_VECTORS = ("p_pred", "v_pred", "a_ref", "a_cmd", "d_hat")
YAW_MEMORY = ("yaw_ref", "yaw_rate_ref", "yaw_goal", "yaw_rate_cmd")


def bits(x: float) -> str:
    return f"{struct.unpack('<I', struct.pack('<f', x))[0]:08x}"


def ibits(n: int) -> str:
    return f"{int(n) & 0xFFFFFFFF:08x}"


def word_float(w: str) -> float:
    return struct.unpack("<f", struct.pack("<I", int(w, 16)))[0]


def word_int(w: str) -> int:
    u = int(w, 16)
    return u - (1 << 32) if u & 0x80000000 else u


# ---- structs -> words -------------------------------------------------------------------

def path_words(path) -> tuple[list[str], list[str]]:
    count = int(path.count)
    w = [ibits(path.kind), *(bits(path.origin[k]) for k in range(3)),
         *(bits(path.direction[k]) for k in range(3)), bits(path.length), bits(path.radius),
         ibits(path.clockwise), bits(path.amplitude), bits(path.wavelength), ibits(count),
         ibits(path.closed)]
    points = [bits(path.points[i][k]) for i in range(count) for k in range(3)] if count else []
    return w, points


def config_words(cfg) -> list[str]:
    w = [bits(getattr(cfg.axis[k], f)) for k in range(3) for f in LIMIT_FIELDS]
    return w + [ibits(getattr(cfg, f)) if f in CONFIG_INTS else bits(getattr(cfg, f))
                for f in CONFIG_FIELDS]


def memory_words(m) -> list[str]:
    w = [bits(getattr(m, f)[k]) for f in MEMORY_VECTORS for k in range(3)]
    w += [bits(m.thrust), *(bits(getattr(m, f)) for f in YAW_MEMORY), ibits(m.initialized)]
    for warm in m.warm:
        if len(warm.active) != WARM_ACTIVE:
            raise ValueError(f"SIL records are for N = {WARM_ACTIVE - 3} "
                             f"(warm start of {len(warm.active)} ids)")
        w += [ibits(warm.tag), ibits(warm.phase), ibits(warm.n_active),
              *(ibits(x) for x in warm.active)]
    return w + [*(bits(m.z_pred[k]) for k in range(3)), bits(m.backoff)]


def guidance_words(g) -> list[str]:
    return [bits(g.s), bits(g.progress), *(bits(g.last_pos[k]) for k in range(3)),
            ibits(g.lap), ibits(g.magic), ibits(g.kind), ibits(g.segment), ibits(g.done)]


def state_words(st) -> list[str]:
    return [*(bits(st.p[k]) for k in range(3)), *(bits(st.v[k]) for k in range(3)),
            *(bits(st.a[k]) for k in range(3)),
            *(bits(st.R[i][k]) for i in range(3) for k in range(3))]


def flight_input_words(chain: int, path, cfg, guidance, memory, st, yaw) -> list[str]:
    """yaw: None (the config's yaw mode) or the per-step override, rad."""
    path_w, points_w = path_words(path)
    yaw_w = [ibits(0), bits(0.0)] if yaw is None else [ibits(1), bits(yaw)]
    return [ibits(chain), *path_w, *config_words(cfg), *guidance_words(guidance),
            *memory_words(memory), *state_words(st), *yaw_w, bits(path.corner_tolerance),
            *points_w]


def output_words(status: int, cmd, guidance, memory, chain_ok: int) -> list[str]:
    w = [ibits(status), ibits(cmd.error), ibits(chain_ok), bits(cmd.thrust)]
    for arr in (cmd.body_rates, cmd.jerk, cmd.acc_cmd, cmd.disturbance):
        w += [bits(arr[k]) for k in range(3)]
    w.append(bits(cmd.yaw_ref))
    for arr in (cmd.vtp.vtp, cmd.vtp.nearest):
        w += [bits(arr[k]) for k in range(3)]
    w += [bits(cmd.vtp.cross_track), bits(cmd.vtp.progress), ibits(cmd.vtp.mode),
          ibits(cmd.status), ibits(cmd.health)]
    w += [bits(cmd.initial[k][i]) for k in range(3) for i in range(3)]
    w += [bits(cmd.axis_target[k]) for k in range(3)]
    w += [bits(getattr(cmd.limits[k], f)) for k in range(3) for f in LIMIT_FIELDS]
    for k in range(3):
        r = cmd.axis[k]
        w += [ibits(r.status), ibits(r.iterations)]
        for arr in (r.jerk, r.position, r.velocity, r.acceleration):
            w += [bits(arr[i]) for i in range(len(arr))]
    return w + guidance_words(guidance) + memory_words(memory)


# ---- words -> structs ---------------------------------------------------------------------

def read_flight_inputs(ffi, types: str, w: list[str]) -> dict:
    """The structs of one flight input record (points kept alive in the result)."""
    f, i = word_float, word_int
    count = i(w[13])
    if len(w) != FLIGHT_N_FIXED + 3 * count:
        raise ValueError(f"flight record with count {count} has {len(w)} words")
    path = ffi.new(f"{types}path_t *")
    path.kind = i(w[1])
    path.origin = [f(x) for x in w[2:5]]
    path.direction = [f(x) for x in w[5:8]]
    path.length, path.radius = f(w[8]), f(w[9])
    path.clockwise = i(w[10])
    path.amplitude, path.wavelength = f(w[11]), f(w[12])
    path.count, path.closed = count, i(w[14])
    path.corner_tolerance = f(w[STATE_AT + 20])
    pts = w[FLIGHT_N_FIXED:]
    points = ffi.new(f"{types}real[{max(count, 1)}][3]",
                     [[f(pts[3 * j + k]) for k in range(3)] for j in range(count)] or None)
    path.points = points if count else ffi.NULL
    cfg = ffi.new(f"{types}flight_config_t *")
    for k in range(3):
        for n, name in enumerate(LIMIT_FIELDS):
            setattr(cfg.axis[k], name, f(w[15 + 6 * k + n]))
    for n, name in enumerate(CONFIG_FIELDS):
        setattr(cfg, name, (i if name in CONFIG_INTS else f)(w[33 + n]))
    g = ffi.new(f"{types}guidance_t *")
    gw = w[56:66]
    g.s, g.progress = f(gw[0]), f(gw[1])
    g.last_pos = [f(x) for x in gw[2:5]]
    g.lap, g.magic, g.kind, g.segment, g.done = (i(x) for x in gw[5:10])
    mem = ffi.new(f"{types}flight_memory_t *")
    mw = w[MEMORY_AT:STATE_AT]
    for n, name in enumerate(MEMORY_VECTORS):
        setattr(mem, name, [f(x) for x in mw[3 * n:3 * n + 3]])
    mem.thrust = f(mw[15])
    for n, name in enumerate(YAW_MEMORY):
        setattr(mem, name, f(mw[16 + n]))
    mem.initialized = i(mw[16 + len(YAW_MEMORY)])
    for k in range(3):
        ww = mw[MEMORY_REALS + WARM_WORDS * k:MEMORY_REALS + WARM_WORDS * (k + 1)]
        warm = mem.warm[k]
        warm.tag, warm.phase, warm.n_active = int(ww[0], 16), i(ww[1]), i(ww[2])
        warm.active = [i(x) for x in ww[3:]]
    tw = mw[MEMORY_REALS + 3 * WARM_WORDS:]
    mem.z_pred = [f(x) for x in tw[0:3]]
    mem.backoff = f(tw[3])
    st = ffi.new(f"{types}flight_state_t *")
    s0 = STATE_AT
    st.p = [f(x) for x in w[s0:s0 + 3]]
    st.v = [f(x) for x in w[s0 + 3:s0 + 6]]
    st.a = [f(x) for x in w[s0 + 6:s0 + 9]]
    st.R = [[f(x) for x in w[s0 + 9 + 3 * r:s0 + 12 + 3 * r]] for r in range(3)]
    yaw = f(w[s0 + 19]) if i(w[s0 + 18]) else None
    return {"chain": i(w[0]), "path": path, "points": points, "config": cfg, "guidance": g,
            "guidance_words": gw, "memory": mem, "memory_words": mw, "state": st, "yaw": yaw}
