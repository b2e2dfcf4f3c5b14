# A shot through hdrfilm, in the two styles of a make-driven batch job
# (docs/sequences.md).  Frames are $(IN)/f.NNNN.exr; pictures go to
# $(OUT)/o.NNNN.png; both styles write the same bytes.
#
#   make -f shot.mk -j2 per-frame IN=frames OUT=out-a   # one chain per frame
#   make -f shot.mk per-shot IN=frames OUT=out-b        # one stream for the shot
#
# Per frame: each frame's statistics (in parallel under make -j), one merge
# for the shot, then one tone-mapping chain per frame, all with the merged
# statistics, so the shot does not flicker.  Per shot: the same two passes,
# each a single pipeline over the whole sequence, paying the tools' start-up
# once per shot instead of once per frame.

IN      ?= frames
OUT     ?= out
BIN     ?=
TONEMAP ?= --op reinhard02
DISPLAY ?= --display sRGB
DITHER  ?= --bits 8

FRAMES  := $(sort $(wildcard $(IN)/f.*.exr))
NUMBERS := $(patsubst $(IN)/f.%.exr,%,$(FRAMES))
STATS   := $(NUMBERS:%=$(OUT)/st.%.json)
PNGS    := $(NUMBERS:%=$(OUT)/o.%.png)

.PHONY: per-frame per-shot clean
.DELETE_ON_ERROR:

# ---- per frame
per-frame: $(PNGS)

$(OUT)/st.%.json: $(IN)/f.%.exr | $(OUT)
	$(BIN)hdrtonemap $(TONEMAP) $< --stats-out $@

$(OUT)/shot.json: $(STATS)
	$(BIN)hdrtonemap --stats-in $^ --stats-out $@

$(OUT)/o.%.png: $(IN)/f.%.exr $(OUT)/shot.json
	$(BIN)hdrtonemap $(TONEMAP) --stats-in $(OUT)/shot.json $< \
	  | $(BIN)hdrgamma $(DISPLAY) | $(BIN)hdrdither $(DITHER) -o $@

# ---- per shot
per-shot: | $(OUT)
	$(BIN)hdrtonemap $(TONEMAP) '$(IN)/f.#.exr' --stats-out $(OUT)/shot.json
	$(BIN)hdrtonemap $(TONEMAP) --stats-in $(OUT)/shot.json '$(IN)/f.#.exr' \
	  | $(BIN)hdrgamma $(DISPLAY) | $(BIN)hdrdither $(DITHER) -o '$(OUT)/o.#.png'

$(OUT):
	mkdir -p $@

clean:
	rm -rf $(OUT)
