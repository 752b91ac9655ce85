# SynthHands toolkit. Every target sets itself up: `make setup` is idempotent and the others depend on it.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

CONFIG   ?= demo
DATA     ?= data/$(CONFIG)
WORKERS  ?= 1

.PHONY: setup dataset assets test test-quick test-blender test-slow lint bench clean tracker-demo ablations

setup: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e '.[dev,cluster]'
	@touch $(STAMP)

# The main job: build the data set of configs/$(CONFIG).yaml into $(DATA), validate it and write
# a preview sheet. Resumes where a stopped build left off.
dataset: setup
	$(VENV)/bin/synthhands build configs/$(CONFIG).yaml --out $(DATA) --workers $(WORKERS)
	$(VENV)/bin/synthhands validate $(DATA)
	$(VENV)/bin/synthhands preview $(DATA) $(DATA)/preview.png
	@echo "data set: $(DATA)  (preview: $(DATA)/preview.png)"

# The tracker end to end on a fresh machine, no downloaded weights: generate a training set, train
# small HALNet and JORNet models, generate a held-out 150-frame sequence, track it (video, sheet)
# and evaluate it (error table, kinematic ablation). Finished steps are skipped on a rerun.
TRACKER_DEMO ?= runs/tracker_demo
TD_SET = --set "data.train=[$(TRACKER_DEMO)/train]" --set "data.val=[$(TRACKER_DEMO)/val]"
tracker-demo: setup
	$(VENV)/bin/synthhands build configs/tracker_demo/train.yaml --out $(TRACKER_DEMO)/train --workers 2
	$(VENV)/bin/synthhands build configs/tracker_demo/val.yaml --out $(TRACKER_DEMO)/val --workers 2
	test -f $(TRACKER_DEMO)/halnet/best.pt || $(VENV)/bin/synthhands train halnet configs/train/halnet_tracker_demo.yaml $(TD_SET) --set log.out_dir=$(TRACKER_DEMO)/halnet
	test -f $(TRACKER_DEMO)/jornet/best.pt || $(VENV)/bin/synthhands train jornet configs/train/jornet_tracker_demo.yaml $(TD_SET) --set log.out_dir=$(TRACKER_DEMO)/jornet
	$(VENV)/bin/synthhands build configs/tracker_demo/test.yaml --out $(TRACKER_DEMO)/test --workers 1
	$(VENV)/bin/synthhands track $(TRACKER_DEMO)/test --halnet $(TRACKER_DEMO)/halnet/best.pt --jornet $(TRACKER_DEMO)/jornet/best.pt --out $(TRACKER_DEMO)/track
	$(VENV)/bin/synthhands eval-tracker $(TRACKER_DEMO)/test --halnet $(TRACKER_DEMO)/halnet/best.pt --jornet $(TRACKER_DEMO)/jornet/best.pt --out $(TRACKER_DEMO)/eval --ablation
	@echo "tracker demo: $(TRACKER_DEMO)/track/*/overlay.mp4, sheet.jpg; errors: $(TRACKER_DEMO)/eval/table.txt"

# The paper's ablations: builds, trains every variant, evaluates all on one held-out test set and
# writes $(ABLATIONS)/report/results.md. SCALE=tiny (minutes), mini (2 CPU cores, <= 2 hours),
# paper (a GPU machine or a cluster). Resumes where it stopped.
SCALE ?= mini
ABLATIONS ?= runs/ablations/$(SCALE)
ablations: setup
	$(VENV)/bin/synthhands ablations $(SCALE) --out $(ABLATIONS) $(if $(EGODEXTER),--egodexter $(EGODEXTER))

assets: setup
	$(VENV)/bin/synthhands assets build

test: setup
	$(PY) -m pytest -m "not slow" -q

test-quick: setup
	$(PY) -m pytest -m "not slow and not blender" -q

test-blender: setup
	$(PY) -m pytest -m "blender" -q

test-slow: setup
	$(PY) -m pytest -m "slow" -q

lint: setup
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

bench: setup
	$(PY) benchmarks/run_all.py $(ARGS)

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
