"""scripts/eval_dagger.py finds what the distillation finished: each round's student at every
training seed, never a student whose train-pt left no policy."""

import importlib.util
from pathlib import Path

from orca_lerobot.student.train import last_pretrained

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("eval_dagger", ROOT / "scripts" / "eval_dagger.py")
eval_dagger = importlib.util.module_from_spec(spec)
spec.loader.exec_module(eval_dagger)


def test_rounds_and_seeds_found_only_when_finished(tmp_path, pt_checkpoint):
    d = tmp_path / "pt_joint"
    r0 = pt_checkpoint(d / "students" / "round0")
    r10 = pt_checkpoint(d / "students" / "round10", seed=7)  # a loop whose acting seed is 7
    pt_checkpoint(d / "students" / "round1", step=500)  # still training: an early checkpoint
    (d / "students" / "round_old").mkdir()
    s2 = pt_checkpoint(d / "students" / "round10_s2", seed=2)
    pt_checkpoint(d / "students" / "round1_s1", seed=1)  # a seed of a round without its student
    last_pretrained(d / "students" / "round0_s1").mkdir(parents=True)  # killed before its first save
    assert eval_dagger.rounds(d) == {0: {0: r0}, 10: {7: r10, 2: s2}}
    assert list(eval_dagger.rounds(d)) == [0, 10]  # numeric order, not "round10" < "round2"
    assert eval_dagger.record_name("pt_joint", "round10", 2) == "distill_pt_joint_round10_s2"
    assert eval_dagger.record_name("pt_joint", "round0", 0) == "distill_pt_joint_round0"  # seed 0: its old name
