# Batch retraining: one target per scenario config (*.toml) in this folder.
#
#   make -C pipelines -j2 all     # retrain every scenario, two at a time
#   make -C pipelines slice       # one scenario
#   make -C pipelines clean       # forget the stamps (the store keeps its artifacts)
#   make -C pipelines cluster     # every scenario in one `cutpipe run --scheduler` call
#   make -C pipelines cluster SCHEDULER=tcp://scheduler:8786   # on the lab's Dask cluster
#
# A scenario is rebuilt when its config, the cutpipe config, a recording it
# reads, a folder its demo globs match in (a new demo) or an artifact it made
# in the store is newer than its stamp, or missing (a changed or moved store).
# The stamps live in the store ($(STORE)/.stamps/<name>.done, whose
# dependencies `cutpipe run --stamp` writes into <name>.done.d), so another
# STORE has its own stamps and a store moved away leaves none. Inside a run the
# store skips every stage whose artifact already exists for the same inputs and
# parameters, so scenarios sharing recordings share their ingest, calibration
# and alignment. Parallel jobs are safe: every artifact is written to a
# temporary folder and renamed into place; the first rename wins.
CUTPIPE ?= ../.venv/bin/cutpipe
STORE   ?= ../out/store
STAMPS  := $(STORE)/.stamps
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
	rm -rf $(STAMPS)   # the stamps of this STORE; its artifacts stay

# All scenarios as one task graph on a Dask cluster (docs/cluster.md): shared recordings
# and calibrations are computed once, independent ones in parallel. Always runs; the store
# skips what it has.
SCHEDULER ?= $(or $(CUTPIPE_SCHEDULER),local:2)
.PHONY: cluster
cluster:
	$(CUTPIPE) run $(addsuffix .toml,$(SCENARIOS)) --out $(STORE) --scheduler $(SCHEDULER) --quiet

-include $(wildcard $(STAMPS)/*.done.d)
