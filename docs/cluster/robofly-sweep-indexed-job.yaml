# A sweep fanned out as a Kubernetes Indexed Job: pod k runs shard k+1 of N of the same sweep
# file; a last step (`robofly merge`, below) combines the shard folders into one report.
#
# Assumptions (adapt to your cluster):
# * an image with the robofly binary and this repository's config/ at /opt/robofly
#   (e.g. built from the repository with `cargo build --release -p robofly`);
# * a ReadWriteMany volume `robofly-runs` mounted at /runs for the shard folders;
# * no DDS traffic may leave the pod: run the sweep over iceoryx2 (shared memory inside the
#   pod, `transport = "iceoryx2"` in the sweep file), or keep ROS 2 and give the container
#   CAP_SYS_ADMIN so that `robofly sweep` can move itself into a private network namespace with
#   only the loopback (its default; never pass --host-network here).
apiVersion: batch/v1
kind: Job
metadata:
  name: robofly-seed-sweep
spec:
  completionMode: Indexed
  completions: 8          # N: the number of shards
  parallelism: 8
  backoffLimit: 16
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: shard
          image: registry.example.org/robofly:latest
          workingDir: /opt/robofly
          env:
            - name: N
              value: "8"  # = completions
          command: ["/bin/sh", "-c"]
          # A retried pod resumes its own shard folder instead of starting it again.
          args:
            - |
              set -e
              I=$((JOB_COMPLETION_INDEX + 1))
              DIR=/runs/seed/shard-$I-of-$N
              if [ -f "$DIR/sweep.toml" ]; then
                exec robofly sweep --resume "$DIR" -q
              fi
              exec robofly sweep config/sweeps/seed.toml --shard "$I/$N" --out "$DIR" -q
          resources:
            requests: { cpu: "2", memory: "1Gi" }
          securityContext:
            capabilities: { add: ["SYS_ADMIN"] }   # only for ROS 2 in a private namespace
          volumeMounts:
            - { name: runs, mountPath: /runs }
      volumes:
        - name: runs
          persistentVolumeClaim: { claimName: robofly-runs }
# When the Job has completed:
#   robofly merge --out /runs/seed/merged /runs/seed/shard-*-of-8
