# Batch retraining: one target per scenario config (*.toml) in this folder.
#
#   make -C pipelines -j2 all     # retrain every scenario, two at a time
#   make -C pipelines slice       # one scenario
#   make -C pipelines clean       # forget the stamps (the store keeps its artifacts)
#   make -C pipelines cluster     # every scenario in one `cutpipe run --scheduler` call
#   make -C pipelines cluster SCHEDULER=tcp://scheduler:8786   # on the lab's Dask cluster
#
# A scenario is rebuilt when its config, the cutpipe config or a recording it
# reads is newer than its stamp (.stamps/<name>.done, whose dependencies
# `cutpipe run --stamp` writes into .stamps/<name>.done.d). Inside a run the
# store skips every stage whose artifact already exists for the same inputs and
# parameters, so scenarios sharing recordings share their ingest, calibration
# and alignment. Parallel jobs are safe: every artifact is written to a
# temporary folder and renamed into place; the first rename wins.
CUTPIPE ?= ../.venv/bin/cutpipe
STORE   ?= ../out/store
STAMPS  := .stamps
SCENARIOS := $(basename $(wildcard *.toml))

.PHONY: all clean list $(SCENARIOS)

all: $(SCENARIOS)

list:
	@echo $(SCENARIOS)

$(SCENARIOS): %: $(STAMPS)/%.done

$(STAMPS)/%.done: %.toml
	@mkdir -p $(STAMPS)
	$(CUTPIPE) run $< --out $(STORE) --stamp $@ --quiet

clean:
	rm -rf $(STAMPS)

# All scenarios as one task graph on a Dask cluster (docs/cluster.md): shared recordings
# and calibrations are computed once, independent ones in parallel. Always runs; the store
# skips what it has.
SCHEDULER ?= $(or $(CUTPIPE_SCHEDULER),local:2)
.PHONY: cluster
cluster:
	$(CUTPIPE) run $(addsuffix .toml,$(SCENARIOS)) --out $(STORE) --scheduler $(SCHEDULER) --quiet

-include $(wildcard $(STAMPS)/*.done.d)
