# The texkit samples: a small asset build, the way a pipeline would run it.
#   make -C samples [-j] [TEXKIT_BIN=../build/bin] [TEXKIT_RUN=launcher]
# Inputs are generated (no binary files committed); outputs go to out/.
# TEXKIT_RUN is put before every texkit command: a build farm's launcher
# (remote execution, sandbox, timing) fills it in.
TEXKIT_BIN ?= ../build/bin
TEXKIT_RUN ?=
OUT ?= out
MKMIP := $(TEXKIT_RUN) $(TEXKIT_BIN)/mkmip
BUMP2NORMAL := $(TEXKIT_RUN) $(TEXKIT_BIN)/bump2normal
MKSAT := $(TEXKIT_RUN) $(TEXKIT_BIN)/mksat
LATLONG2CUBE := $(TEXKIT_RUN) $(TEXKIT_BIN)/latlong2cube
CUBE2LATLONG := $(TEXKIT_RUN) $(TEXKIT_BIN)/cube2latlong
DIFFUSE := $(TEXKIT_RUN) $(TEXKIT_BIN)/diffuse-convolve
TEXFILTER := $(TEXKIT_RUN) $(TEXKIT_BIN)/texfilter
TEXRENDER := $(TEXKIT_RUN) $(TEXKIT_BIN)/texrender

# A failed step leaves no target behind.
.DELETE_ON_ERROR:

TEXTURES := $(OUT)/bricks.tx $(OUT)/photo.exr $(OUT)/bumps-normal.tx
TABLES   := $(OUT)/bricks.sat.exr
ENVMAPS  := $(OUT)/sky-cube.exr $(OUT)/sky-latlong.exr $(OUT)/sky-diffuse.exr $(OUT)/sky-ggx.exr
PREVIEWS := $(OUT)/bricks-pyramid.png $(OUT)/bumps-normal.png $(OUT)/sky-cross.png \
            $(OUT)/sky-ball.png
FILTERS  := $(OUT)/horizon-ewa-vs-exact.png $(OUT)/horizon-filters.png

all: $(TEXTURES) $(TABLES) $(ENVMAPS) $(PREVIEWS) $(FILTERS) $(OUT)/contact-sheet.png \
     $(OUT)/texrender-sheet.png

$(OUT):
	mkdir -p $@

# Generated sources: an 8-bit sRGB tileable texture, a float HDR "photo".
$(OUT)/bricks.png: | $(OUT)
	oiiotool --pattern checker:width=32:height=16:color1=0.6,0.25,0.15:color2=0.8,0.75,0.7 512x512 3 \
	  --pattern noise:type=gaussian:mean=1:stddev=0.08 512x512 3 --mul -d uint8 -o $@
$(OUT)/photo-src.exr: | $(OUT)
	oiiotool --pattern fill:topleft=4,3,2:topright=0.2,0.3,0.5:bottomleft=0.05,0.05,0.04:bottomright=1,0.9,0.7 1000x750 3 \
	  --pattern noise:type=gaussian:mean=1:stddev=0.05 1000x750 3 --mul -d half -o $@

# A tileable height map: soft bumps.
$(OUT)/bumps.exr: | $(OUT)
	oiiotool --pattern noise:type=uniform:min=0:max=1:seed=7 256x256 1 --blur:wrap=periodic 15x15 \
	  -d float -o $@

# An HDR sky: blue at the zenith fading to a brown horizon, and a sun.
$(OUT)/sky-src.exr: | $(OUT)
	oiiotool --pattern fill:top=0.2,0.4,1.2:bottom=0.3,0.25,0.2 512x256 3 \
	  --box:color=40,36,30:fill=1 300,60,308,68 -d half -o $@

# Environment: lat-long -> OpenEXR cube map -> lat-long again, and a cross
# of the faces to look at.
$(OUT)/%-cube.exr: $(OUT)/%-src.exr
	$(LATLONG2CUBE) $< -o $@
$(OUT)/%-latlong.exr: $(OUT)/%-cube.exr
	$(CUBE2LATLONG) $< -o $@
$(OUT)/%-cross.png: $(OUT)/%-src.exr
	$(LATLONG2CUBE) --layout hcross --size 64 -d uint8 $< -o $@

# Lighting: the irradiance map (E/pi) with its nine SH coefficients, a GGX
# roughness MIP chain, and a ball shaded by both, to look at.
$(OUT)/%-diffuse.exr: $(OUT)/%-src.exr
	$(DIFFUSE) $< -o $@
$(OUT)/%-ggx.exr: $(OUT)/%-src.exr
	$(DIFFUSE) --mips --width 128 $< -o $@
$(OUT)/%-ball.png: $(OUT)/%-src.exr
	$(DIFFUSE) --shade sphere --shade-size 128 --ggx 0.3 --kd 0.6 --ks 0.4 -d uint8 $< -o $@

# Colour texture -> MIP texture (tileable: periodic wrap, sharp filter).
$(OUT)/%.tx: $(OUT)/%.png
	$(MKMIP) --filter lanczos3 --wrap periodic $< -o $@

# HDR image -> MIP texture, exact box filter on odd sizes.
$(OUT)/photo.exr: $(OUT)/photo-src.exr
	$(MKMIP) $< -o $@

# Height -> normal map -> MIP normal texture with Toksvig variance in alpha,
# through a pipe.
$(OUT)/%-normal.tx: $(OUT)/%.exr
	$(BUMP2NORMAL) --wrap periodic --scale 40 $< -o - | \
	  $(MKMIP) --normal-map --variance-alpha --wrap periodic - -o $@

# An 8-bit normal map to look at (unorm: flat is 128,128,255).
$(OUT)/%-normal.png: $(OUT)/%.exr
	$(BUMP2NORMAL) --wrap periodic --scale 40 -d uint8 $< -o $@

# An exact summed-area table of the 8-bit texture.
$(OUT)/%.sat.exr: $(OUT)/%.png
	$(MKSAT) --verify $< -o $@

# The pyramid as Williams drew it, for looking at.
$(OUT)/%-pyramid.png: $(OUT)/%.png
	$(MKMIP) --layout williams $< -o $@

# The horizon test: a tiled checkerboard receding to the horizon (y = 44 of
# 128), EWA against the exact area-weighted reference (result | exact |
# error), and six filters side by side (point, bilinear, trilinear; aniso,
# ewa, exact).
HORIZON := --quad 52,60,76,60,0,128,128,128 --wrap periodic --size 128x128
$(OUT)/checker.exr: | $(OUT)
	oiiotool --pattern checker:width=16:height=16:color1=0,0,0:color2=1,1,1 256x256 3 -d half -o $@
$(OUT)/horizon-ewa-vs-exact.png: $(OUT)/checker.exr
	$(TEXFILTER) $(HORIZON) --filter ewa --compare $@ $< -o $(@:.png=.exr)
$(OUT)/horizon-%.exr: $(OUT)/checker.exr
	$(TEXFILTER) $(HORIZON) --filter $* $< -o $@
HORIZON_SIX := point bilinear trilinear aniso ewa exact
$(OUT)/horizon-filters.png: $(HORIZON_SIX:%=$(OUT)/horizon-%.exr)
	oiiotool $^ --mosaic 3x2 --ch R,G,B -d uint8 -o $@

# texrender: the techniques on objects, 192x192 each. The checkerboard
# plane to the horizon with five filters; a bump-mapped teapot beside its
# displaced twin (the silhouette shows which is which); marble and wood
# teapots (solid textures); a mirror ball and a rough ball in the sky, the
# rough one from its irradiance and GGX maps; a transparency-mapped cloud
# over the sky.
RENDER := --size 192x192
$(OUT)/plane-%.exr: $(OUT)/checker.exr
	$(TEXRENDER) $(RENDER) --object plane --filter $* $< -o $@
$(OUT)/teapot-bump.exr: $(OUT)/bumps.exr
	$(TEXRENDER) $(RENDER) --object teapot --bump $< --bump-scale 0.04 --light 1,2,3 --ks 0.3 -o $@
$(OUT)/teapot-displaced.exr: $(OUT)/bumps.exr
	$(TEXRENDER) $(RENDER) --object teapot --displace $< --bump-scale 0.04 --light 1,2,3 --ks 0.3 -o $@
$(OUT)/teapot-%.exr: | $(OUT)
	$(TEXRENDER) $(RENDER) --object teapot --solid $* --light 1,2,3 --ks 0.2 -o $@
$(OUT)/ball-mirror.exr: $(OUT)/sky-src.exr
	$(TEXRENDER) $(RENDER) --env $< --kd 0 --ks 1 -o $@
$(OUT)/sky-ggx30.exr: $(OUT)/sky-src.exr
	$(DIFFUSE) --ggx 0.3 --width 128 $< -o $@
$(OUT)/ball-rough.exr: $(OUT)/sky-src.exr $(OUT)/sky-diffuse.exr $(OUT)/sky-ggx30.exr
	$(TEXRENDER) $(RENDER) --env $< --diffuse-map $(OUT)/sky-diffuse.exr \
	  --specular-map $(OUT)/sky-ggx30.exr --kd 0.6 --ks 0.4 -o $@
$(OUT)/cloud.exr: | $(OUT)
	oiiotool --pattern noise:type=uniform:min=0:max=1:seed=3 128x64 1 --blur:wrap=periodic 9x9 \
	  --subc 0.45 --mulc 4 --clamp:min=0:max=1 -d float -o $@
$(OUT)/ball-cloud.exr: $(OUT)/sky-src.exr $(OUT)/cloud.exr
	$(TEXRENDER) $(RENDER) --env $< --opacity $(OUT)/cloud.exr --kd 1 -o $@
PLANES  := point mip-nearest sat ewa exact
RENDERS := $(PLANES:%=$(OUT)/plane-%.exr) $(OUT)/teapot-bump.exr $(OUT)/teapot-displaced.exr \
           $(OUT)/teapot-marble.exr $(OUT)/teapot-wood.exr $(OUT)/ball-mirror.exr \
           $(OUT)/ball-rough.exr $(OUT)/ball-cloud.exr
$(OUT)/texrender-sheet.png: $(RENDERS)
	oiiotool $(foreach f,$^,$(f) --ch R$(,)G$(,)B) --mosaic:pad=4 4x3 -d uint8 -o $@

# One picture of what the pipeline made, for the README (docs/); the
# Williams pyramid has one channel, the rest RGB.
, := ,
SHEET := $(OUT)/bricks-pyramid.png $(OUT)/bumps-normal.png $(OUT)/sky-cross.png \
         $(OUT)/sky-ball.png $(OUT)/horizon-ewa-vs-exact.png $(OUT)/horizon-filters.png
$(OUT)/contact-sheet.png: $(SHEET)
	oiiotool $(foreach f,$^,$(f) $(if $(findstring pyramid,$(f)),--ch 0$(,)0$(,)0,--ch R$(,)G$(,)B) \
	  --fit:pad=1 320x160) --mosaic:pad=4 3x2 -d uint8 -o $@

# The same targets in the order their inputs allow, for fanning out over
# machines (samples/parallel.sh): every target of a level needs only
# targets of earlier levels.
LEVEL1 := $(OUT)/bricks.png $(OUT)/photo-src.exr $(OUT)/bumps.exr $(OUT)/sky-src.exr \
          $(OUT)/checker.exr $(OUT)/cloud.exr $(OUT)/teapot-marble.exr $(OUT)/teapot-wood.exr
LEVEL2 := $(TEXTURES) $(TABLES) $(PREVIEWS) $(OUT)/sky-cube.exr $(OUT)/sky-diffuse.exr \
          $(OUT)/sky-ggx.exr $(OUT)/horizon-ewa-vs-exact.png $(HORIZON_SIX:%=$(OUT)/horizon-%.exr) \
          $(PLANES:%=$(OUT)/plane-%.exr) $(OUT)/teapot-bump.exr $(OUT)/teapot-displaced.exr \
          $(OUT)/ball-mirror.exr $(OUT)/sky-ggx30.exr $(OUT)/ball-cloud.exr
LEVEL3 := $(OUT)/sky-latlong.exr $(OUT)/horizon-filters.png $(OUT)/ball-rough.exr
LEVEL4 := $(OUT)/contact-sheet.png $(OUT)/texrender-sheet.png
print-%:
	@echo $($*)

clean:
	rm -rf $(OUT)

.PHONY: all clean print-%
