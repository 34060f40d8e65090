import numpy as np
import pytest

from letsdrive_plugin.despot import Despot, DespotConfig, ParticleBelief
from letsdrive_plugin.despot.problems import RockSample, Tag, Tiger
from letsdrive_plugin.despot.problems.tiger import LISTEN, OPEN_LEFT, OPEN_RIGHT
from letsdrive_plugin.despot.solver import _group_order


def tiger_value(p_left: float, gamma: float = 0.95, acc: float = 0.85) -> float:
    """Exact optimal value of Tiger (opening ends the episode) by value iteration on a belief grid."""
    grid = np.linspace(0, 1, 2001)
    v = np.zeros_like(grid)
    for _ in range(400):
        hear_left = acc * grid + (1 - acc) * (1 - grid)
        post_l = acc * grid / hear_left
        post_r = (1 - acc) * grid / (1 - hear_left)
        listen = -1 + gamma * (hear_left * np.interp(post_l, grid, v) + (1 - hear_left) * np.interp(post_r, grid, v))
        v = np.maximum.reduce([listen, grid * -100 + (1 - grid) * 10, grid * 10 + (1 - grid) * -100])
    return float(np.interp(p_left, grid, v))


def tiger_particles(p_left: float, k: int) -> np.ndarray:
    n_left = int(round(p_left * k))
    return np.array([[0]] * n_left + [[1]] * (k - n_left), np.int64)


def search(model, particles, seed=0, **cfg):
    cfg.setdefault("scenarios", len(particles))
    return Despot(model, DespotConfig(**cfg)).search(particles, np.random.default_rng(seed))


def all_nodes(root):
    stack = [root]
    while stack:
        b = stack.pop()
        yield b
        for q in b.children or []:
            stack.extend(q.children.values())


def test_bounds_bracket_the_value_and_the_gap_shrinks():
    model = Tiger()
    parts = tiger_particles(0.5, 2000)
    gaps = []
    for trials in (1, 5, 40, 300):
        r = search(model, parts, trials=trials)
        assert r.stats.root_lower <= r.stats.root_upper + 1e-9
        gaps.append(r.stats.root_upper - r.stats.root_lower)
        for b in all_nodes(r.root):
            assert b.lower <= b.upper + 1e-9
    assert all(a >= b - 1e-9 for a, b in zip(gaps, gaps[1:])) and gaps[-1] < 0.2 * gaps[0]
    v = tiger_value(0.5)
    assert r.stats.root_lower - 0.5 <= v <= r.stats.root_upper + 0.5  # sampling error of 2000 scenarios


# At 0.97 one more listen is worth 7.22 against 6.70 for opening (exact values from
# tiger_value); a trial that ends on a terminal action must still update its node to see it.
@pytest.mark.parametrize("lazy", [False, True])
@pytest.mark.parametrize("p_left, best", [(0.5, LISTEN), (0.97, LISTEN), (0.99, OPEN_RIGHT), (0.01, OPEN_LEFT)])
def test_tiger_optimal_action(p_left, best, lazy):
    assert search(Tiger(), tiger_particles(p_left, 500), trials=200, lazy=lazy).action == best


def test_lazy_search_bounds_only_the_actions_trials_take():
    model = RockSample(7, 8)
    belief = ParticleBelief(model, model.initial_particles(), np.random.default_rng(0))
    parts = belief.sample(100, np.random.default_rng(1))
    eager = search(model, parts, seed=5, trials=60)
    lazy = search(model, parts, seed=5, trials=60, lazy=True)
    assert lazy.stats.nodes < eager.stats.nodes / 2
    closed = 0
    for b in all_nodes(lazy.root):
        for q in b.children or []:
            assert q.opened or not q.visits  # a trial bounds what it takes
            closed += not q.opened
            for c in q.children.values():
                assert (c.lower > -np.inf) == q.opened and c.children is None or q.opened
                assert c.lower <= c.upper + 1e-9
    assert closed > 0
    # Both searches bracket the same value.
    assert lazy.stats.root_lower <= eager.stats.root_upper + 1e-9
    assert eager.stats.root_lower <= lazy.stats.root_upper + 1e-9
    again = search(model, parts, seed=5, trials=60, lazy=True)
    assert (again.action, again.stats.nodes, again.stats.root_lower) == \
           (lazy.action, lazy.stats.nodes, lazy.stats.root_lower)


def test_trial_budget_is_deterministic():
    model = RockSample(7, 8)
    belief = ParticleBelief(model, model.initial_particles(), np.random.default_rng(0))
    parts = belief.sample(100, np.random.default_rng(1))
    a = search(model, parts, seed=5, trials=60)
    b = search(model, parts, seed=5, trials=60)
    assert (a.action, a.stats.trials, a.stats.nodes, a.stats.root_lower, a.stats.root_upper) == \
           (b.action, b.stats.trials, b.stats.nodes, b.stats.root_lower, b.stats.root_upper)
    from letsdrive_plugin.despot.episode import run_episode

    cfg = DespotConfig(scenarios=50, trials=30)
    runs = [run_episode(model, cfg, 3, max_steps=15) for _ in range(2)]
    assert [(r.discounted_return, r.steps, r.trials_per_step) for r in runs][0] == \
           [(r.discounted_return, r.steps, r.trials_per_step) for r in runs][1]


class OneHot:
    def __init__(self, action, n):
        self.action, self.n = action, n

    def prior(self, nodes):
        p = np.zeros((len(nodes), self.n))
        p[:, self.action] = 1.0
        return p

    def value(self, nodes):
        return None


def test_tree_rows_form_a_consistent_tree():
    """Every node seen through the views sits where its history says: one level below its
    parent, holding the part of the parent's scenarios its observation selects."""
    model = RockSample(7, 8)
    belief = ParticleBelief(model, model.initial_particles(), np.random.default_rng(0))
    r = search(model, belief.sample(200, np.random.default_rng(1)), trials=300, pruning=0.1)
    nodes = list(all_nodes(r.root))
    assert len(nodes) == r.stats.nodes > 1024  # past the tree's first allocation
    for b in nodes:
        assert len(b.history()) == b.depth and b.weight == pytest.approx(len(b.scenarios) / 200)
        for q in b.children or []:
            assert q.parent.index == b.index and q.visits <= b.visits
            obs = list(q.children)
            assert obs == sorted(obs)
            kids = np.concatenate([c.scenarios for c in q.children.values()] or [np.zeros(0, int)])
            assert set(kids) <= set(b.scenarios) and len(set(kids)) == len(kids)
            for o, c in q.children.items():
                assert c.obs == o and c.parent.index == q.index and c.history()[-1] == (q.action, o)


def test_puct_prior_steers_the_first_trials():
    model = Tiger()
    parts = tiger_particles(0.5, 200)
    plain = search(model, parts, trials=1)
    first = [q.action for q in plain.root.children if q.visits]
    assert first != [OPEN_LEFT]
    guided = Despot(model, DespotConfig(scenarios=200, trials=3, puct=1000.0), OneHot(OPEN_LEFT, 3))
    r = guided.search(parts, np.random.default_rng(0))
    visits = {q.action: q.visits for q in r.root.children}
    assert visits[OPEN_LEFT] == 3 and visits[LISTEN] == 0


class ConstantValue:
    def __init__(self):
        self.calls = []

    def prior(self, nodes):
        return None

    def value(self, nodes):
        self.calls.append(len(nodes))
        return np.full(len(nodes), -7.0), np.full(len(nodes), LISTEN)


def test_value_initialiser_replaces_the_default_policy_for_new_nodes():
    guide = ConstantValue()
    r = Despot(Tiger(), DespotConfig(scenarios=100, trials=4), guide).search(tiger_particles(0.5, 100), np.random.default_rng(0))
    nodes = list(all_nodes(r.root))
    assert sum(guide.calls) == len(nodes) == r.stats.nodes
    assert guide.calls[0] == 1 and all(c > 1 for c in guide.calls[1:])  # the root, then one call per expansion
    for b in nodes:
        assert b.default_value == pytest.approx(0.95 ** b.depth * b.weight * -7.0)


class Boundless(ConstantValue):
    def value(self, nodes):
        return np.full(len(nodes), 1e6), np.full(len(nodes), LISTEN)


def test_a_value_above_the_upper_bound_is_overruled_by_the_default_policy():
    """A learned value no return can reach would close its node (the root's gap, and so the
    search, at once): such nodes take the default policy's value instead."""
    parts = tiger_particles(0.5, 100)
    plain = Despot(Tiger(), DespotConfig(scenarios=100, trials=4)).search(parts, np.random.default_rng(0))
    r = Despot(Tiger(), DespotConfig(scenarios=100, trials=4), Boundless()).search(parts, np.random.default_rng(0))
    assert r.stats.trials == 4 and r.stats.overruled == r.stats.nodes > 1
    assert r.root.default_value == pytest.approx(plain.root.default_value)
    assert plain.stats.overruled == 0


class Unknowing(ConstantValue):
    def value(self, nodes):
        return np.full(len(nodes), np.nan), np.full(len(nodes), LISTEN)


def test_a_nan_value_leaves_the_node_to_the_default_policy():
    """Guidance that cannot value a node says NaN; the node is bounded as if unguided."""
    parts = tiger_particles(0.5, 100)
    plain = Despot(Tiger(), DespotConfig(scenarios=100, trials=4)).search(parts, np.random.default_rng(0))
    r = Despot(Tiger(), DespotConfig(scenarios=100, trials=4), Unknowing()).search(parts, np.random.default_rng(0))
    assert r.stats.unvalued == r.stats.nodes == plain.stats.nodes > 1 and r.stats.overruled == 0
    assert [b.default_value for b in all_nodes(r.root)] == pytest.approx([b.default_value for b in all_nodes(plain.root)])
    assert r.action == plain.action


def test_rocksample_model():
    m = RockSample(7, 8)
    s = np.array([[6, 3, 0b1000], [2, 0, 0b0001], [2, 0, 0b0000], [0, 0, 0]], np.int64)
    _, r, _, t = m.step(s, 1, np.zeros(4))  # East
    assert r[0] == 10 and t[0] and not t[1:].any()
    _, r, _, _ = m.step(s, 4, np.zeros(4))  # Sample: good rock 0 at (2, 0), bad, none
    assert list(r[1:]) == [10, -10, -100]
    _, r, _, _ = m.step(s, 2, np.zeros(4))  # South into the wall
    assert list(r[1:]) == [-100, -100, -100]
    _, _, o, _ = m.step(s[1:2], 5, np.array([0.999]))  # Check rock 0 from its own cell is exact
    assert o[0] == 1
    ub, (lb, a) = m.upper_bound(s), m.lower_bound(s)
    assert a == 1 and np.all(ub >= lb - 1e-9) and len(m.initial_particles()) == 4096


class GenericTag(Tag):
    """Tag rolled out by the solver's generic (Python, recursive) rollout."""

    def rollout(self, states, streams, scenarios, depth, horizon):
        return None


def default_move(model, states, scenarios, depth, streams, max_policy_sim_len=90):
    s = Despot(model, DespotConfig(scenarios=len(streams[0]), trials=1, max_policy_sim_len=max_policy_sim_len))
    return s.default_move(states, scenarios, depth, streams)


def test_tag_compiled_rollout_matches_the_generic_one():
    rng, tag = np.random.default_rng(3), Tag()
    parts = tag.initial_particles()[rng.integers(0, 3364, 120)]
    for seed in (4, 5):  # the same model, a new search's streams: its outcomes are not the last search's
        streams = np.random.default_rng(seed).random((91, 120))
        v, a = default_move(tag, parts, np.arange(120), 0, streams)
        gv, ga = default_move(GenericTag(), parts, np.arange(120), 0, streams)
        assert a == ga and v == pytest.approx(gv, abs=1e-9)


# With rollouts shorter than the tree is deep, a trace would end a step early for the nodes
# below: the search must roll those out afresh (only actions with the same outcome share).
@pytest.mark.parametrize("sim_len, most_rolled_out", [(90, 0.8), (5, 0.95)])
def test_nodes_sharing_a_rollout_have_their_own_rollouts_value(sim_len, most_rolled_out):
    """Children reached by the default action take their bounds from the parent's rollout trace,
    and actions with the same outcome (a move into a wall, a missed Tag) share one rollout: each
    node's default move must still be what a fresh rollout of its own particles gives."""
    m, calls = Tag(), []
    rollout = m.rollout
    m.rollout = lambda *a: calls.append(1) or rollout(*a)
    belief = ParticleBelief(m, m.initial_particles(), np.random.default_rng(0))
    belief.update(0, 20)  # the robot is in cell 20 (top row): North is a wall there
    solver = Despot(m, DespotConfig(scenarios=100, trials=15, pruning=0.01, max_policy_sim_len=sim_len))
    r = solver.search(belief.sample(100, np.random.default_rng(1)), np.random.default_rng(2))
    nodes = list(all_nodes(r.root))
    assert len(calls) < most_rolled_out * len(nodes)
    for b in nodes:
        v, a = default_move(GenericTag(), b.states, b.scenarios, b.depth, r.streams, sim_len)
        assert b.default_action == a and b.default_value == pytest.approx(m.discount ** b.depth * v, abs=1e-9)


def test_pruning_keeps_bounds_consistent_on_tag():
    m = Tag()
    belief = ParticleBelief(m, m.initial_particles(), np.random.default_rng(0))
    # lambda = 0.1: strong enough that this belief's tree collapses some nodes (0.01 does not).
    r = search(m, belief.sample(100, np.random.default_rng(1)), trials=50, pruning=0.1)
    collapsed = 0
    for b in all_nodes(r.root):
        # Pruning collapses upper bounds to the default move, so lower <= upper need not hold
        # there; but a lower bound is always a plan's value: at least the default move's and
        # never above the true (SP) bound of the node's scenarios.
        sp = m.discount ** b.depth * m.upper_bound(b.states).sum() / 100
        assert b.default_value - 1e-9 <= b.lower <= sp + 1e-9
        collapsed += b.children is not None and b.upper == b.default_value
        if b.children:  # a collapsed node keeps the lower bound its actions proved
            assert b.lower == pytest.approx(max([b.default_value] + [q.lower for q in b.children]))
    assert collapsed > 0 and r.stats.trials >= 1 and 0 <= r.action < 5


@pytest.mark.parametrize("distinct", [3, 40])  # bucketed, and past the bucket limit (sorted)
def test_observation_groups_are_stable_and_sorted(distinct):
    rng = np.random.default_rng(distinct)
    obs = rng.integers(0, distinct, 300) * 7919
    keep = rng.random(300) < 0.8
    order, cuts = _group_order(obs, keep)
    idx = np.flatnonzero(keep)
    assert np.array_equal(order, idx[np.argsort(obs[idx], kind="stable")])
    assert np.array_equal(cuts, np.r_[0, np.flatnonzero(np.diff(obs[order])) + 1, len(order)])


def test_initial_belief_is_shuffled_before_resampling():
    # Tag's 3364 initial particles are its 841 states tiled four times, in order; systematic
    # resampling of that ordered list would draw 125 states four times each.
    m = Tag()
    belief = ParticleBelief(m, m.initial_particles(), np.random.default_rng(0))
    drawn = belief.sample(500, np.random.default_rng(1))
    assert len(np.unique(drawn, axis=0)) > 350
    assert sorted(map(tuple, belief.initial)) == sorted(map(tuple, m.initial_particles()))


@pytest.mark.parametrize("visit_bonus", [0.0, 0.5])
def test_a_shield_limits_the_final_choice_but_not_the_search(visit_bonus):
    """With the tiger surely on the left, opening the right door is best; forbidden it, the
    best allowed action; with nothing of the root's allowed, the unshielded choice."""
    parts = tiger_particles(0.99, 500)
    config = DespotConfig(scenarios=500, trials=200, visit_bonus=visit_bonus)
    free = Despot(Tiger(), config).search(parts, np.random.default_rng(0))
    assert free.action == OPEN_RIGHT
    no_right = np.array([a != OPEN_RIGHT for a in range(3)])
    shielded = Despot(Tiger(), config).search(parts, np.random.default_rng(0), no_right)
    assert shielded.action == LISTEN and shielded.stats.trials == free.stats.trials
    assert shielded.root.lower == free.root.lower  # the same tree: the shield only picks from it
    nothing = Despot(Tiger(), config).search(parts, np.random.default_rng(0), np.zeros(3, bool))
    assert nothing.action == free.action
