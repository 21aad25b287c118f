"""The cluster profile on a real scheduler: a single-node SLURM on this machine, the quick
profile run through ``profiles/slurm`` and locally, tables compared (issue 21, item 6).

    sudo .venv/bin/python bench/slurm_single_node.py [--work DIR] [--variants default,poll5]
                                                     [--no-accounting-check] [--stop]

What it does, from scratch and idempotently (needs root and the Debian package registry):

1. installs ``slurmctld slurmd slurm-client slurmdbd munge mariadb-server`` (Debian 12:
   Slurm 22.05) if missing, starts munged (the package's key), MariaDB (bound to
   127.0.0.1), slurmdbd, slurmctld and slurmd directly (no systemd); slurmd under
   ``nice -n 10``, so that the jobs it starts run niced. ``slurm.conf``: one node with
   this host's CPUs and RealMemory (``slurmd -C``), one partition ``granwave`` of it,
   proctrack/linuxproc, task/none, select/cons_tres (no cgroups), accounting through
   slurmdbd with ``AccountingStorageEnforce=associations``; account ``granwave`` with the
   invoking user in it (the plugin validates the account with ``sacctmgr``);
2. checks ``sinfo``, ``srun hostname``, ``sbatch --wait`` and that ``sacct`` sees the job;
3. clones the repository twice under ``--work`` (its HEAD), runs the quick profile
   (``--configfile config/quick.yaml``) once with ``--profile profiles/local`` and once
   per variant with ``--profile profiles/slurm --default-resources slurm_account=granwave
   slurm_partition=granwave`` (variant ``default``: the plugin's own polling; ``pollN``:
   ``--slurm-init-seconds-before-status-checks N``);
4. compares every ``results/*.csv`` byte for byte (and every per-run csv), and takes each
   job's times from the Snakemake logs and ``sacct``: local duration, SLURM duration as
   the workflow sees it (submission to the finish being noticed), queue wait, run time in
   the allocation, the lag until the status poll noticed the end;
5. writes ``bench/results/slurm.{csv,json,md}`` and ``bench/results/slurm_run.log`` (the
   setup checks and the runs' logs, trimmed to the job lines).

``--no-accounting-check`` also runs a one-rule workflow against the same cluster with
accounting switched off (``AccountingStorageType=accounting_storage/none``), once with the
plugin's default status command (``sacct``, which then fails) and once with
``--slurm-status-command squeue``, and restores accounting afterwards
(``--no-accounting-only``: that check alone, merged into existing results). ``--stop`` stops the
daemons at the end (slurmd, slurmctld, slurmdbd, MariaDB, munged).

No smoke mode and not in the test suite (tests/test_bench_smoke.py lists it in NO_SMOKE):
it needs root, installs system packages and starts system daemons; a run takes about 12
minutes on 2 cores. Nor in CI: see the note in bench/results/slurm.md.
"""

from __future__ import annotations

import argparse
import filecmp
import getpass
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import RESULTS, parse_log, write_results  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("slurmctld", "slurmd", "slurm-client", "slurmdbd", "munge", "mariadb-server")
ACCOUNT = PARTITION = CLUSTER = "granwave"
DB_PASS = "granwave-slurmdbd"  # local-only database (bound to 127.0.0.1), throwaway
SLURM_CONF = Path("/etc/slurm/slurm.conf")
SLURMDBD_CONF = Path("/etc/slurm/slurmdbd.conf")
LOGDIR = Path("/var/log/slurm")
PROFILE_ARGS = ("--configfile", "config/quick.yaml")
TRANSCRIPT: list[str] = []


def log(msg: str) -> None:
    print(msg, flush=True)
    TRANSCRIPT.append(msg)


def sh(cmd: str | list[str], check: bool = True, quiet: bool = False, **kw) -> str:
    """Run a command; its stdout (and stderr, merged) as text."""
    shell = isinstance(cmd, str)
    proc = subprocess.run(cmd, shell=shell, text=True, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, **kw)
    if not quiet:
        log(f"$ {cmd if shell else ' '.join(cmd)}\n{proc.stdout.rstrip()}")
    if check and proc.returncode:
        raise RuntimeError(f"failed ({proc.returncode}): {cmd}\n{proc.stdout}")
    return proc.stdout


def ok(cmd: str) -> bool:
    return subprocess.run(cmd, shell=True, stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL).returncode == 0


def wait_for(cmd: str, what: str, seconds: float = 60) -> None:
    end = time.time() + seconds
    while not ok(cmd):
        if time.time() > end:
            raise RuntimeError(f"{what} did not come up ({cmd})")
        time.sleep(1)


# ---------------------------------------------------------------- setup


def install() -> None:
    missing = [p for p in PACKAGES if not ok(f"dpkg -s {p} 2>/dev/null | grep -q 'ok installed'")]
    if missing:
        env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
        sh("apt-get update -qq", env=env, quiet=True)
        sh(["apt-get", "install", "-y", "-qq", "--no-install-recommends", *missing], env=env,
           quiet=True)
    log("packages: " + sh("dpkg-query -W -f='${Package} ${Version}\\n' " + " ".join(PACKAGES),
                          quiet=True).strip().replace("\n", ", "))


def start_munge() -> None:
    key = Path("/etc/munge/munge.key")
    if not key.exists():
        sh("mungekey --create --keyfile /etc/munge/munge.key || "
           "dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024", quiet=True)
        sh("chown munge:munge /etc/munge/munge.key && chmod 600 /etc/munge/munge.key")
    if not ok("munge -n | unmunge"):
        sh("install -d -o munge -g munge -m 755 /run/munge")
        sh("runuser -u munge -- /usr/sbin/munged")
        wait_for("munge -n | unmunge", "munged")
    log("munged: credential round trip ok")


def start_mariadb() -> None:
    if not ok("mariadb -e 'select 1'"):
        sh("install -d -o mysql -g mysql -m 755 /run/mysqld")
        LOGDIR.mkdir(parents=True, exist_ok=True)
        subprocess.Popen(["nice", "-n", "10", "/usr/sbin/mariadbd", "--user=mysql",
                          "--bind-address=127.0.0.1"], stdout=open(LOGDIR / "mariadb.log", "a"),
                         stderr=subprocess.STDOUT, start_new_session=True)
        wait_for("mariadb -e 'select 1'", "MariaDB")
    sh(["mariadb", "-e",
        "CREATE DATABASE IF NOT EXISTS slurm_acct_db; "
        f"CREATE USER IF NOT EXISTS 'slurm'@'localhost' IDENTIFIED BY '{DB_PASS}'; "
        f"ALTER USER 'slurm'@'localhost' IDENTIFIED BY '{DB_PASS}'; "
        "GRANT ALL ON slurm_acct_db.* TO 'slurm'@'localhost'; FLUSH PRIVILEGES;"], quiet=True)
    log("MariaDB: slurm_acct_db ready")


def node_line() -> str:
    """This host as slurmd sees it (CPUs, sockets, cores, RealMemory)."""
    return sh("slurmd -C", quiet=True).splitlines()[0].strip()


def write_confs(accounting: bool) -> None:
    host = socket.gethostname()
    acct = ("AccountingStorageType=accounting_storage/slurmdbd\n"
            "AccountingStorageHost=localhost\nAccountingStorageEnforce=associations\n"
            if accounting else "AccountingStorageType=accounting_storage/none\n")
    SLURM_CONF.parent.mkdir(parents=True, exist_ok=True)
    SLURM_CONF.write_text(f"""# written by bench/slurm_single_node.py: a one-node cluster
ClusterName={CLUSTER}
SlurmctldHost={host}
SlurmUser=slurm
AuthType=auth/munge
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile={LOGDIR}/slurmctld.log
SlurmdLogFile={LOGDIR}/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
{acct}MinJobAge=300
ReturnToService=2
{node_line()} State=UNKNOWN
PartitionName={PARTITION} Nodes={host} Default=YES MaxTime=INFINITE State=UP
""")
    SLURMDBD_CONF.write_text(f"""AuthType=auth/munge
DbdHost=localhost
SlurmUser=slurm
PidFile=/run/slurmdbd.pid
LogFile={LOGDIR}/slurmdbd.log
StorageType=accounting_storage/mysql
StorageHost=localhost
StorageUser=slurm
StoragePass={DB_PASS}
StorageLoc=slurm_acct_db
""")
    shutil.chown(SLURMDBD_CONF, "slurm", "slurm")
    SLURMDBD_CONF.chmod(0o600)


def running(name: str) -> bool:
    return ok(f"pgrep -x {name}")


def start_slurm(accounting: bool = True) -> None:
    for d in ("/var/spool/slurmctld", "/var/spool/slurmd", str(LOGDIR)):
        Path(d).mkdir(parents=True, exist_ok=True)
    sh(f"chown slurm:slurm /var/spool/slurmctld {LOGDIR}")
    old = [c.read_text() if c.exists() else "" for c in (SLURM_CONF, SLURMDBD_CONF)]
    write_confs(accounting)
    if old[1] != SLURMDBD_CONF.read_text() and running("slurmdbd"):
        stop_pid("/run/slurmdbd.pid")  # a changed slurmdbd.conf: restart slurmdbd
    if old[0] != SLURM_CONF.read_text() and (running("slurmctld") or running("slurmd")):
        stop_slurm(dbd=False)  # a changed slurm.conf: restart the controller and node
    if accounting:
        if running("slurmdbd") and not ok("sacctmgr -n list cluster"):
            stop_pid("/run/slurmdbd.pid")  # up but not answering (e.g. a stale password)
        if not running("slurmdbd"):
            sh("slurmdbd")
        wait_for("sacctmgr -n list cluster", "slurmdbd")
        user = getpass.getuser()
        for listing, add in (
                ("list cluster format=cluster", f"add cluster {CLUSTER}"),
                ("list account format=account", f"add account {ACCOUNT}"),
                (f"list assoc user={user} account={ACCOUNT} format=account",
                 f"add user {user} Account={ACCOUNT} DefaultAccount={ACCOUNT}")):
            names = sh(f"sacctmgr -n -P {listing}", quiet=True).split()
            if (CLUSTER if "cluster" in listing else ACCOUNT) not in names:
                sh(f"sacctmgr -i {add}")
    if not running("slurmctld"):
        sh("slurmctld")
    wait_for("scontrol ping | grep -q UP", "slurmctld")
    if not running("slurmd"):
        sh("nice -n 10 slurmd")
    wait_for(f"sinfo -h -N -o %T -p {PARTITION} | grep -q idle", "the node", 60)


def stop_pid(pidfile: str) -> None:
    """SIGTERM the daemon named by a pid file and wait (up to 15 s) for it to go."""
    p = Path(pidfile)
    if p.exists():
        pid = int(p.read_text().split()[0])
        try:
            os.kill(pid, 15)
            for _ in range(30):
                os.kill(pid, 0)
                time.sleep(0.5)
        except ProcessLookupError:
            pass


def stop_slurm(dbd: bool = True) -> None:
    """Stop the daemons this script starts (by their pid files / exact names)."""
    for pidfile in ("/run/slurmd.pid", "/run/slurmctld.pid") + (("/run/slurmdbd.pid",) if dbd
                                                                 else ()):
        stop_pid(pidfile)
    log(f"stopped slurmd, slurmctld{', slurmdbd' if dbd else ''}")


def stop_all() -> None:
    stop_slurm()
    if ok("mariadb -e 'select 1'"):
        sh("mariadb-admin shutdown", check=False)
    pid = Path("/run/munge/munged.pid")
    if pid.exists():
        sh(f"kill {int(pid.read_text())}", check=False)
    log("stopped MariaDB and munged")


def smoke_checks() -> dict[str, str]:
    sh("sinfo")
    host = sh(f"srun -A {ACCOUNT} -p {PARTITION} hostname").strip().splitlines()[-1]
    script = Path("/tmp/granwave_slurm_check.sh")
    script.write_text("#!/bin/sh\nhostname\nnproc\n")
    out = sh(f"sbatch --wait --parsable -A {ACCOUNT} -p {PARTITION} -o /tmp/granwave_sbatch.out "
             f"{script}")
    jobid = out.strip().splitlines()[-1]
    time.sleep(1)
    state = sh(f"sacct -X -n -P -j {jobid} -o State").strip()
    return {"srun_hostname": host, "sbatch_job": jobid, "sacct_state": state,
            "node": node_line(), "slurm": sh("sinfo --version", quiet=True).strip()}


# ---------------------------------------------------------------- the runs


def clone(dest: Path) -> None:
    if dest.exists():
        shutil.rmtree(dest)
    sh(["git", "clone", "-q", str(ROOT), str(dest)], quiet=True)


def snakemake(clone_dir: Path, args: list[str], logfile: Path) -> float:
    """Run the quick profile in a clone with this venv's Snakemake; wall seconds."""
    env = {**os.environ, "PYTHONPATH": str(clone_dir)}
    exe = str(Path(sys.executable).with_name("snakemake"))
    cmd = ["nice", "-n", "10", exe, *PROFILE_ARGS, *args]
    log(f"$ (cd {clone_dir} && {' '.join(cmd)})  > {logfile.name}")
    t0 = time.time()
    with open(logfile, "w") as fh:
        rc = subprocess.run(cmd, cwd=clone_dir, env=env, stdout=fh,
                            stderr=subprocess.STDOUT).returncode
    wall = time.time() - t0
    log(f"  exit {rc}, {wall:.1f} s")
    if rc:
        raise RuntimeError(f"snakemake failed, see {logfile}")
    return wall


def wildcards_of(text: str) -> dict[int, str]:
    """Per jobid, its wildcards (to match the two runs' jobs)."""
    out, job = {}, None
    for line in text.splitlines():
        s = line.strip()
        if m := re.match(r"^jobid: (\d+)$", s):
            job = int(m.group(1))
            out[job] = ""
        elif job is not None and s.startswith("wildcards:"):
            out[job] = s.split(":", 1)[1].strip()
    return out


def sacct_times(ids: list[str]) -> pd.DataFrame:
    out = sh(f"sacct -X -n -P -j {','.join(ids)} -o JobIdRaw,Submit,Start,End,State",
             quiet=True)
    names = ("slurm_jobid", "submit", "begin", "finish", "state")
    rows = [dict(zip(names, ln.split("|"), strict=True)) for ln in out.strip().splitlines()]
    df = pd.DataFrame(rows)
    for c in ("submit", "begin", "finish"):
        df[c] = pd.to_datetime(df[c])
    return df


def job_table(local_log: str, slurm_logs: dict[str, str]) -> pd.DataFrame:
    local = parse_log(local_log)
    local["wildcards"] = local["jobid"].map(wildcards_of(local_log)).fillna("")
    local["local_s"] = (local["end"] - local["start"]).dt.total_seconds()
    rows = local[["rule", "wildcards", "local_s"]].copy()
    for name, text in slurm_logs.items():
        sl = parse_log(text)
        sl["wildcards"] = sl["jobid"].map(wildcards_of(text)).fillna("")
        sl["seen_s"] = (sl["end"] - sl["start"]).dt.total_seconds()
        sa = sacct_times(sl["slurm_jobid"].dropna().tolist())
        sl = sl.merge(sa, on="slurm_jobid", how="left")
        sl["queue_s"] = (sl["begin"] - sl["submit"]).dt.total_seconds()
        sl["run_s"] = (sl["finish"] - sl["begin"]).dt.total_seconds()
        sl["detect_s"] = (sl["end"] - sl["finish"]).dt.total_seconds()
        cols = {"seen_s": f"{name}_s", "queue_s": f"{name}_queue_s", "run_s": f"{name}_run_s",
                "detect_s": f"{name}_detect_s", "state": f"{name}_state"}
        rows = rows.merge(sl[["rule", "wildcards", *cols]].rename(columns=cols),
                          on=["rule", "wildcards"], how="outer")
        rows[f"{name}_overhead_s"] = rows[f"{name}_s"] - rows["local_s"]
    return rows


def compare_tables(a: Path, b: Path) -> dict:
    top = sorted(p.name for p in (a / "results").glob("*.csv"))
    per_run = sorted(str(p.relative_to(a)) for p in (a / "results").rglob("*.csv"))
    differ = [n for n in per_run if not (b / n).exists() or not filecmp.cmp(a / n, b / n, False)]
    return {"top_tables": top, "csv_files_compared": len(per_run), "differ": differ,
            "identical": not differ}


def no_accounting_check(work: Path) -> dict:
    """A one-rule workflow with accounting off: the plugin's default vs squeue."""
    start_slurm(accounting=False)
    exe = str(Path(sys.executable).with_name("snakemake"))
    res = {"sacct_message": sh("sacct -X -n", check=False, quiet=True).strip()}
    for label, extra, limit in (("default_status_command", [], 150),
                                ("squeue_status_command", ["--slurm-status-command", "squeue"],
                                 300)):
        d = work / f"noacct_{label}"  # its own folder: the killed run leaves a lock
        if d.exists():
            shutil.rmtree(d)
        d.mkdir(parents=True)
        (d / "Snakefile").write_text(
            'rule all:\n    input: "a.txt"\n\nrule a:\n    output: "a.txt"\n'
            '    resources: runtime=2, mem_mb=100\n    shell: "sleep 2; hostname > {output}"\n')
        cmd = [exe, "--executor", "slurm", "--jobs", "1", "--default-resources",
               f"slurm_account={ACCOUNT}", f"slurm_partition={PARTITION}", *extra]
        t0 = time.time()
        with open(d / f"{label}.log", "w") as fh:
            proc = subprocess.Popen(cmd, cwd=d, stdout=fh, stderr=subprocess.STDOUT,
                                    start_new_session=True)
            try:
                rc = proc.wait(timeout=limit)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, 9)
                proc.wait()
                rc = None
        text = (d / f"{label}.log").read_text()
        res[label] = {"exit": rc, "timed_out_after_s": None if rc is not None else limit,
                      "wall_s": round(time.time() - t0, 1),
                      "job_output_written": (d / "a.txt").exists(),
                      "account_check": next((ln for ln in text.splitlines()
                                             if "account" in ln.lower() and "valid" in ln), ""),
                      "log_tail": [ln for ln in text.splitlines() if ln.strip()][-6:]}
        log(f"no accounting, {label}: {json.dumps(res[label], indent=1)}")
    start_slurm(accounting=True)
    return res


def trimmed(text: str) -> str:
    keep = re.compile(r"^\[|^(local)?rule |jobid|submitted with SLURM|SLURM run ID|Finished|"
                      r"Error|error|Warning|warning|steps \(|Complete log|MinJobAge|account|"
                      r"status quer|Falling back|squeue|sacct|Provided|Job stats|^\w+\s+\d+$")
    return "\n".join(ln for ln in text.splitlines() if keep.search(ln.strip()))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--work", type=Path, default=ROOT / "bench" / "out" / "slurm_single_node")
    ap.add_argument("--variants", default="default",
                    help="comma-separated: default (the plugin's polling) and/or pollN "
                         "(--slurm-init-seconds-before-status-checks N)")
    ap.add_argument("--no-accounting-check", action="store_true")
    ap.add_argument("--no-accounting-only", action="store_true",
                    help="only the no-accounting check, merged into existing slurm.* results")
    ap.add_argument("--stop", action="store_true", help="stop the daemons at the end")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    if os.geteuid() != 0:
        ap.error("needs root (installs packages, starts munged, MariaDB and the SLURM daemons)")
    args.work.mkdir(parents=True, exist_ok=True)

    install()
    start_munge()
    start_mariadb()
    start_slurm(accounting=True)
    checks = smoke_checks()
    if args.no_accounting_only:
        return merge_no_accounting(args.out, no_accounting_check(args.work), args.stop)

    clone(args.work / "local")
    local_wall = snakemake(args.work / "local", ["--profile", "profiles/local"],
                           args.work / "local.log")
    walls, logs, same = {"local": local_wall}, {}, {}
    for variant in args.variants.split(","):
        extra = [] if variant == "default" else [
            "--slurm-init-seconds-before-status-checks", variant.removeprefix("poll")]
        d = args.work / f"slurm_{variant}"
        clone(d)
        walls[variant] = snakemake(d, ["--profile", "profiles/slurm", "--default-resources",
                                       f"slurm_account={ACCOUNT}",
                                       f"slurm_partition={PARTITION}", *extra],
                                   args.work / f"slurm_{variant}.log")
        logs[variant] = (args.work / f"slurm_{variant}.log").read_text()
        same[variant] = compare_tables(args.work / "local", d)
        log(f"tables, local vs slurm {variant}: {same[variant]}")
    noacct = no_accounting_check(args.work) if args.no_accounting_check else None

    table = job_table((args.work / "local.log").read_text(), logs)
    totals = {"wall_s": {k: round(v, 1) for k, v in walls.items()},
              "sum_job_s": {"local": float(table["local_s"].sum()),
                            **{v: float(table[f"{v}_s"].sum()) for v in logs}},
              "mean_overhead_per_job_s": {v: round(float(table[f"{v}_overhead_s"].mean()), 1)
                                          for v in logs},
              "jobs": len(table)}
    extra = {"checks": checks, "totals": totals, "tables_identical": same,
             "no_accounting": noacct, "required": REQUIRED}
    write_results("slurm", table, summary(table, totals, same, checks, noacct), extra, args.out)
    (args.out / "slurm_run.log").write_text(
        "\n".join(TRANSCRIPT) + "\n\n== local run\n" + trimmed((args.work / "local.log")
                                                                .read_text())
        + "".join(f"\n\n== slurm run ({v})\n" + trimmed(t) for v, t in logs.items()) + "\n")
    if args.stop:
        stop_all()
    return 0 if all(s["identical"] for s in same.values()) else 1


def merge_no_accounting(out: Path, noacct: dict, stop: bool) -> int:
    """Put a rerun of the no-accounting check into the existing slurm.* results."""
    data = json.loads((out / "slurm.json").read_text())
    data["no_accounting"] = noacct
    (out / "slurm.json").write_text(json.dumps(data, indent=2, default=float) + "\n")
    table = pd.read_csv(out / "slurm.csv", keep_default_na=False, na_values=[""])
    table["wildcards"] = table["wildcards"].fillna("")
    (out / "slurm.md").write_text(summary(table, data["totals"], data["tables_identical"],
                                          data["checks"], noacct).rstrip() + "\n")
    with open(out / "slurm_run.log", "a") as fh:
        fh.write("\n\n== no-accounting check (rerun)\n" + "\n".join(TRANSCRIPT) + "\n")
    if stop:
        stop_all()
    return 0


REQUIRED = {
    "status": "sacct (slurmdbd accounting) by default; without accounting sacct fails and "
              "the workflow hangs silently; --slurm-status-command squeue works instead if "
              "MinJobAge >= 3 x --slurm-init-seconds-before-status-checks (default 40 s)",
    "account": "validated with sacctmgr (user associations), else sshare; with accounting "
               "the account must exist and the user be in it; without accounting both come "
               "back empty and the plugin proceeds unvalidated",
    "partition": "passed as -p; sinfo for a default partition if none is given",
    "other": "scontrol show config (MinJobAge, MaxArraySize); sbatch, scancel",
}


def summary(table: pd.DataFrame, totals: dict, same: dict, checks: dict,
            noacct: dict | None) -> str:
    """The markdown note; the numbers are filled in from the run."""
    fmt = table.copy()
    return "\n".join([
        "# The quick profile on a single-node SLURM (bench/slurm_single_node.py)",
        "",
        f"{checks['slurm']}, one node `{checks['node']}`, partition `{PARTITION}` of its "
        "CPUs; accounting through slurmdbd + MariaDB. `srun hostname` -> "
        f"`{checks['srun_hostname']}`; `sbatch --wait` job {checks['sbatch_job']}: "
        f"sacct `{checks['sacct_state']}`.",
        "",
        "Wall time of the whole quick profile (s): "
        + ", ".join(f"{k} {v}" for k, v in totals["wall_s"].items())
        + f"; {totals['jobs']} jobs. Mean overhead per job (SLURM duration as the workflow "
        "sees it minus the local duration, s): "
        + ", ".join(f"{k} {v}" for k, v in totals["mean_overhead_per_job_s"].items()) + ".",
        "",
        "Tables: " + "; ".join(f"{k}: {'byte-identical' if v['identical'] else 'DIFFER'} "
                              f"({v['csv_files_compared']} csv files, "
                              f"{', '.join(v['top_tables'])})" for k, v in same.items()),
        "",
        "Per job (s): `local_s` the local run; `<variant>_s` submission to the finish being "
        "noticed; `_queue_s` sacct Submit -> Start; `_run_s` Start -> End; `_detect_s` End -> "
        "noticed by the status poll; `_overhead_s` = `<variant>_s` - `local_s`.",
        "",
        fmt.to_markdown(index=False, floatfmt=".0f"),
        "",
        "## What the executor plugin (snakemake-executor-plugin-slurm 2.8.0) required",
        "",
        *[f"- **{k}**: {v}" for k, v in REQUIRED.items()],
        "",
        *([f"Accounting off (`AccountingStorageType=accounting_storage/none`), a one-rule "
           f"workflow (`sleep 2`): `sacct` says \"{noacct['sacct_message']}\". With the "
           "plugin's default status command the job ran and wrote its output, but the "
           "workflow never noticed: "
           + (f"killed after {noacct['default_status_command']['timed_out_after_s']} s"
              if noacct["default_status_command"]["exit"] is None
              else f"exit {noacct['default_status_command']['exit']}")
           + " (each failed query drops the jobs from the plugin's active list, 2.8.0). With "
           f"`--slurm-status-command squeue`: exit {noacct['squeue_status_command']['exit']} "
           f"in {noacct['squeue_status_command']['wall_s']} s. The account is then not "
           "validated (`sacctmgr` refuses, `sshare` answers empty) and sbatch accepts it."]
          if noacct else []),
        "",
        "## Found on the way",
        "",
        "- `profiles/slurm` could not start a real run: the Snakefile reads `workflow.cores` "
        "(the mpi_ranks check), which a non-local run without `--cores` refuses (\"Workflow "
        "requires a total number of cores to be defined\"); the dry-run test sets cores to 1 "
        "and hid it. The profile now sets `cores: 200` (with the slurm executor it caps the "
        "cores of the jobs in flight, as `jobs: 200` caps their number).",
        "- Most of the overhead is the plugin's polling: after a check that saw a job finish "
        "the next comes `--slurm-init-seconds-before-status-checks` (40 s) later, and each "
        "check that finds nothing finished adds 10 s (up to 180 s); every job's `default_s` "
        "is 40 or 91 s whatever its length. "
        "For the hours-long vibrate jobs of the real profiles this is noise; for the quick "
        "profile it doubles the wall time.",
        "",
        "## What one node cannot show",
        "",
        "MPI across nodes (`engine.mpi_ranks` > a node's cores), a shared filesystem's "
        "latency (here the same disk: `latency-wait` never waited), real queue waits behind "
        "other users, node failures (`NODE_FAIL`, `--slurm-requeue`, excluded nodes), "
        "`--clusters` (multi-cluster), cgroup enforcement of `--mem` (task/none, no cgroups "
        "in this container) and timeouts of the estimated runtimes under a busy scheduler.",
        "",
        "## Not in CI",
        "",
        "It needs root, installs six system packages (with MariaDB) and starts five daemons; "
        "one run is about 12 minutes on 2 cores (setup under a minute once installed, the "
        "local run 2.6 min, the two SLURM runs 5.6 and 3.5 min, the no-accounting check "
        "4 min), most of a 15-minute suite and beside it on the same 2 cores the timings "
        "would mean nothing. The dry run of the profile stays in the suite "
        "(tests/test_workflow.py); this script is for a person with root to rerun.",
    ])


if __name__ == "__main__":
    sys.exit(main())
