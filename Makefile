# Two commands set everything up on a fresh machine:
#   make demo   -- virtual environment, install, side-by-side ISPH / delta-ISPH demo
#   make test   -- virtual environment, install with test extras, all tests + notebooks
#   make lab    -- the same environment, JupyterLab on notebooks/ at 127.0.0.1 (prints its URL)
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
export MPLBACKEND := Agg

# make lab LAB_PORT=8899 LAB_TOKEN=secret: port and token (default 8888 and a random token);
# LAB_STATE holds the lab's settings (news pop-up off) and workspaces, out of the repository.
LAB_PORT  ?= 8888
LAB_TOKEN ?=
LAB_STATE ?= $(CURDIR)/$(VENV)/lab
LAB_ROOT  := $(if $(filter 0,$(shell id -u)),--allow-root,)

.PHONY: demo test lab clean

$(VENV)/.installed-test: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test,notebooks]"
	touch $@

demo: $(VENV)/.installed-test
	$(PY) -m isph_teach.studies.demo --out demo-output

test: $(VENV)/.installed-test
	$(PY) -m pytest tests
	ISPH_TEACH_STATIC=1 $(PY) -m pytest --nbval-lax --nbval-sanitize-with notebooks/sanitize.cfg -p no:cacheprovider notebooks

# The server runs without MPLBACKEND (Agg would hide every figure) and without
# ISPH_TEACH_STATIC (the sliders are live); the browser test starts it with this target.
lab: $(VENV)/.installed-test
	@mkdir -p "$(LAB_STATE)/settings/@jupyterlab/apputils-extension" "$(LAB_STATE)/workspaces"
	@echo '{"fetchNews": "false", "checkForUpdates": false}' \
	    > "$(LAB_STATE)/settings/@jupyterlab/apputils-extension/notification.jupyterlab-settings"
	@token='$(LAB_TOKEN)'; [ -n "$$token" ] || token=$$($(PY) -c 'import secrets; print(secrets.token_hex(24))'); \
	echo "JupyterLab on notebooks/: http://127.0.0.1:$(LAB_PORT)/lab?token=$$token"; \
	exec env -u MPLBACKEND -u ISPH_TEACH_STATIC \
	    JUPYTERLAB_SETTINGS_DIR="$(LAB_STATE)/settings" JUPYTERLAB_WORKSPACES_DIR="$(LAB_STATE)/workspaces" \
	    $(VENV)/bin/jupyter lab --no-browser $(LAB_ROOT) --ip=127.0.0.1 --port=$(LAB_PORT) --port-retries=0 \
	    --IdentityProvider.token="$$token" --ServerApp.root_dir="$(CURDIR)/notebooks" \
	    --LabApp.expose_app_in_browser=True

clean:
	rm -rf $(VENV) demo-output runs
