# The README's commands. `make setup` is idempotent: it reuses .venv when it is already there.
PY312 := $(shell command -v python3.12 >/dev/null 2>&1 && python3.12 -c '' 2>/dev/null && echo python3.12 || ls -d $${PYENV_ROOT:-$$HOME/.pyenv}/versions/3.12*/bin/python3.12 2>/dev/null | tail -n 1)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup test bench lint demo report report-quick report-distill students distill clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@test -n "$(PY312)" || { echo "python3.12 not found (lerobot 0.6.1 needs Python 3.12)"; exit 1; }
	@test -x $(PY) || $(PY312) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[dev]"
	@touch $(STAMP)

# One pytest worker per core, at most 4 (pytest-xdist): the suite is one process's work otherwise.
test: setup
	$(PY) -m pytest -n auto --maxprocesses=4

lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

# The main job on the embedded default (simulation, local data, no hardware, no network).
demo: setup
	$(PY) scripts/demo.py

bench: setup
	$(PY) scripts/bench_sim.py --out reports/bench_sim.json
	$(PY) scripts/bench_pt.py --out reports/bench_pt.json
	$(PY) scripts/bench_ppo.py --out reports/bench_ppo.json

# The paper's tables at the protocol (32 x 60 s per cell, 95% intervals), the claims as tests, the
# robustness grid, the proxy, the reconstruction and tracking studies: reports/README.md. Cells run on
# every core and through the cache (reports/evals/): a rerun evaluates only what changed.
report: setup
	$(PY) scripts/make_report.py --mode full --prune-stale

# The same code at tiny budgets (throwaway policies where policies/ lacks them): reports/quick/README.md.
report-quick: setup
	$(PY) scripts/make_report.py --mode quick

# Every PT student of the report (train-pt, CPU budget) at training seeds 0-2 on the dataset the
# shipped PT-Joint and PT-Motor were trained on, DAgger's round 0 (orca-lerobot distill writes it):
# seed 0 with its card, pt_joint and pt_motor to policies/<name> (skipped when shipped from the same
# data), the ablations to outputs/students/<name>; seeds 1-2 in outputs/train/<name>_s<k> (all out
# of git but policies/; the report reads their committed records under reports/evals/<name>[_s<k>]/
# when the weights are not here). Finished runs are reused.
STUDENT_DATA := outputs/distill/pt_joint/datasets/round0
students: setup
	$(PY) scripts/train_students.py --dataset-root $(STUDENT_DATA) --repo-id local/distill_pt_joint_round0 --seeds 0 1 2

# The whole distillation (issue 14): the DAgger rounds of configs/distill/pt_joint.yaml (each
# round's student at seeds 0-2), every other PT variant over training seeds 0-2 on the final
# aggregate (PT-Joint's three are round 2's, same file, budget and data: shipped with its card, not
# trained again; linked as $(DISTILL)/train/pt_joint_s<k> for the report), and the DAgger effect
# on the target cells (reports/dagger.md; students trained longer in $(DISTILL)/longer join it);
# each step resumes or reuses what it finished (a killed student is trained again). The students
# go under $(DISTILL)/ (out of git) until the teacher meets its targets and they replace policies/.
# make distill DISTILL=DIR does the whole of it (the loop too) in DIR.
DISTILL := outputs/distill/pt_joint
distill: setup
	@start=$$(date +%s); \
	$(PY) -m orca_lerobot.cli distill --config configs/distill/pt_joint.yaml --out_dir=$(DISTILL) && \
	{ test -f $(DISTILL)/policies/pt_joint/model.safetensors || \
		$(PY) -m orca_lerobot.cli ship-policy --run $(DISTILL)/students/round2 --out $(DISTILL)/policies/pt_joint; } && \
	$(PY) scripts/train_students.py --dataset-root $(DISTILL)/datasets/aggregate2 --repo-id local/distill_pt_joint_aggregate2 \
		--exclude pt_joint --seeds 0 1 2 --train-root $(DISTILL)/train --policies $(DISTILL)/policies --students $(DISTILL)/ablations && \
	$(PY) scripts/eval_dagger.py --distill-dir $(DISTILL) $(if $(wildcard $(DISTILL)/longer),--longer $(DISTILL)/longer) && \
	for k in 1 2; do ln -sfn ../students/round2_s$$k $(DISTILL)/train/pt_joint_s$$k; done && \
	echo "make distill: wall time $$(( $$(date +%s) - start )) s"

# The report of the distilled students (every variant over seeds 0-2, the folders `make distill`
# wrote): reports/distill/. The teacher's and the PPO baselines' records are the main report's
# (reports/distill/evals/<name> links to reports/evals/<name>); the students' are committed there.
report-distill: setup
	$(PY) scripts/make_report.py --mode full --policies $(DISTILL)/policies --students $(DISTILL)/ablations \
		--train-root $(DISTILL)/train --out reports/distill --cache reports/distill/evals --prune-stale

clean:
	rm -rf $(VENV) *.egg-info
