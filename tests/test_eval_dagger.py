"""scripts/eval_dagger.py finds what the distillation finished: each round's student, and the final
dataset's other training seeds, never a round whose train-pt left no policy."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("eval_dagger", ROOT / "scripts" / "eval_dagger.py")
eval_dagger = importlib.util.module_from_spec(spec)
spec.loader.exec_module(eval_dagger)


def _policy(folder: Path) -> Path:
    folder.mkdir(parents=True)
    (folder / "config.json").write_text('{"type": "pt"}')
    return folder


def test_rounds_and_seeds_found_only_when_finished(tmp_path):
    d = tmp_path / "pt_joint"
    r0 = _policy(d / "students" / "round0" / eval_dagger.PRETRAINED)
    r10 = _policy(d / "students" / "round10" / eval_dagger.PRETRAINED)
    (d / "students" / "round1" / eval_dagger.PRETRAINED).mkdir(parents=True)  # killed mid-training: no config
    (d / "students" / "round_old").mkdir()
    s2 = _policy(d / "train" / "pt_joint_s2" / eval_dagger.PRETRAINED)
    _policy(d / "train" / "pt_joint_s0" / eval_dagger.PRETRAINED)  # seed 0 is the last round's student
    _policy(d / "train" / "pt_motor_s1" / eval_dagger.PRETRAINED)  # another variant
    assert eval_dagger.rounds(d) == {0: r0, 10: r10}
    assert list(eval_dagger.rounds(d)) == [0, 10]  # numeric order, not "round10" < "round2"
    assert eval_dagger.extra_seeds(d, "pt_joint") == {2: s2}
