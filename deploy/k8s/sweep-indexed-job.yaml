# The full benchmark suite (suites/benchmark_full.toml) as a Kubernetes Indexed Job: 8 shards, each pod runs `harness sweep --shard K/8` with
# K = JOB_COMPLETION_INDEX (set by Kubernetes for Indexed Jobs), writing to a shared volume. Merge afterwards:
#   harness merge /results/benchmark_full/summary.shard-*-of-8.json --out /results/benchmark_full
# The image is any build of this repository with `cargo build` done and the venv created (`harness setup`).
apiVersion: batch/v1
kind: Job
metadata:
  name: interplay-sweep-benchmark
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 16
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: sweep
          image: interplay:latest
          workingDir: /interplay
          command: ["/bin/sh", "-c"]
          args:
            - ./target/debug/harness sweep --suite suites/benchmark_full.toml --shard "${JOB_COMPLETION_INDEX}/8" --results /results --resume --jobs 2
          resources:
            requests: {cpu: "2", memory: 4Gi}
            limits: {memory: 8Gi}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: interplay-results
