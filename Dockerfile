# alefsi: theory + ALE-FSI simulations (legacy FEniCS 2019 from Debian 12).
#   docker build -t alefsi .
#   docker run --rm -v "$PWD/out:/out" alefsi reproduce --quick --out /out
FROM docker.io/library/debian:bookworm

ENV DEBIAN_FRONTEND=noninteractive \
    PYTHONDONTWRITEBYTECODE=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    OMP_NUM_THREADS=1

# Every Debian package pinned to the bookworm versions the project is tested with; numpy/scipy/
# matplotlib come from Debian (ABI-matched to dolfin).
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      python3-dolfin=2019.2.0~git20230116.bd54183-2 \
      python3-mshr=2019.2.0~git20200924.c27eb18+dfsg1-7 \
      python3-scipy=1.10.1-2 python3-matplotlib=3.6.3-1+b1 python3-pip=23.0.1+dfsg-1 \
      python3-venv=3.11.2-1+b1 python3-pytest=7.2.1-2 python3-setuptools=66.1.1-1+deb12u2 \
      python3-wheel=0.38.4-2 \
 && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/alefsi
COPY pyproject.toml README.md ./
COPY theory ./theory
COPY alefsi ./alefsi
COPY runs ./runs
COPY tests ./tests

# non-editable install into a venv that sees Debian's dolfin; built with Debian's setuptools/wheel
# (--no-build-isolation --no-deps): the image build needs no package index beyond Debian's
RUN /usr/bin/python3 -m venv --system-site-packages /opt/venv \
 && /opt/venv/bin/pip install --no-cache-dir --no-build-isolation --no-deps . \
 && rm -rf /root/.cache build ./*.egg-info

ENV PATH=/opt/venv/bin:$PATH \
    ALEFSI_RUNS=/opt/alefsi/runs
# a non-root user whose home holds the form-compiler cache; /out is writable by anyone so that a
# mounted host folder works whatever its owner
RUN useradd --create-home --uid 1000 alefsi && mkdir -p /out && chmod 1777 /out
ENV HOME=/home/alefsi
USER 1000
WORKDIR /out
ENTRYPOINT ["alefsi"]
CMD ["--help"]
