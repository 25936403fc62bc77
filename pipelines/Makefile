# Batch retraining: one target per scenario config (*.toml) in this folder.
#
#   make -C pipelines -j2 all     # retrain every scenario, two at a time
#   make -C pipelines slice       # one scenario
#   make -C pipelines clean       # forget the stamps (the store keeps its artifacts)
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

-include $(wildcard $(STAMPS)/*.done.d)
