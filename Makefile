# The two commands a new user runs: `make demo` and `make test`. Each creates .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test lint clean vendor-three gl-packages

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

# Reinstall when the project's dependencies change.
$(VENV)/.installed-runtime: pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e .
	touch $@

$(VENV)/.installed-dev: pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(VENV)/.installed-runtime $@

# The renderer draws headless with Mesa's llvmpipe through EGL (CI and servers have no GPU or display).
GL_PACKAGES := libegl1 libgl1 libgl1-mesa-dri libegl-mesa0 libgbm1
gl-packages:
	@dpkg -s $(GL_PACKAGES) >/dev/null 2>&1 || (apt-get -o DPkg::Lock::Timeout=900 update && \
		DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=900 install -y $(GL_PACKAGES))

demo: $(VENV)/.installed-runtime gl-packages
	$(BIN)/loligo demo --render crowd.png

lint: $(VENV)/.installed-dev
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# The profiler viewer's end-to-end test drives Debian's headless chromium (CI runs as root).
test: lint gl-packages
	command -v chromium >/dev/null || (apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y chromium)
	$(BIN)/python -m pytest -n 2

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache .ruff_cache

# The clip viewer's three.js, vendored at a pinned version from npm (never fetched at run time). OrbitControls
# imports 'three' by its bare name: it is pointed at the file beside it, so the page needs no import map.
THREE_VERSION := 0.187.0
THREE_DIR := src/loligo/clipview/static/vendor
vendor-three:
	rm -rf build/three && mkdir -p build/three
	cd build/three && npm install --no-save --no-package-lock --silent three@$(THREE_VERSION)
	cp build/three/node_modules/three/build/three.module.js build/three/node_modules/three/build/three.core.js $(THREE_DIR)/
	cp build/three/node_modules/three/LICENSE $(THREE_DIR)/LICENSE-three.txt
	sed "s#from 'three';#from './three.module.js';#" build/three/node_modules/three/examples/jsm/controls/OrbitControls.js > $(THREE_DIR)/OrbitControls.js
	echo "three $(THREE_VERSION) from npm: build/three.module.js, build/three.core.js, examples/jsm/controls/OrbitControls.js (import path changed to ./three.module.js), LICENSE" > $(THREE_DIR)/VERSION.txt
