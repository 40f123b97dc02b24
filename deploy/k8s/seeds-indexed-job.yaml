# The Table III seed array (deploy/seeds/run_task.sh) as a Kubernetes Indexed Job: 6 variants x 20 training seeds =
# 120 completions, pod K = variant K % 6 with seed K / 6, about 40 min each on 2 cores. Data, runs and validations
# go to one shared ReadWriteMany volume; the first pod generates the data under a lock (38 GB with the float16 mix),
# the others wait.
# A pod that is terminated passes SIGTERM to `harness train`, which saves; its replacement resumes from there.
# Afterwards, in any pod with the volume:
#   WORK=/work/seeds deploy/seeds/compare.sh /work/table3_seeds_array
# The image is any build of this repository with `cargo build` done and the venv created (`harness setup`).
apiVersion: batch/v1
kind: Job
metadata:
  name: interplay-table3-seeds
spec:
  completionMode: Indexed
  completions: 120
  parallelism: 24
  # Retries are counted per index (Kubernetes >= 1.29), so one index that keeps failing does not fail the others;
  # exit 2 is run_task.sh refusing its settings or state, which a retry would not change. podReplacementPolicy:
  # a replacement pod starts only once the old one has terminated (run_task.sh also locks each task).
  backoffLimitPerIndex: 3
  maxFailedIndexes: 12
  podReplacementPolicy: Failed
  podFailurePolicy:
    rules:
      - action: FailIndex
        onExitCodes: {containerName: seed, operator: In, values: [2]}
  template:
    spec:
      restartPolicy: Never
      terminationGracePeriodSeconds: 120
      containers:
        - name: seed
          image: interplay:latest
          workingDir: /interplay
          command: ["/bin/sh", "-c"]
          args:
            - exec env SEEDS=20 DATA=/work/data WORK=/work/seeds deploy/seeds/run_task.sh "${JOB_COMPLETION_INDEX}"
          resources:
            requests: {cpu: "2", memory: 4Gi}
            limits: {memory: 8Gi}
          volumeMounts:
            - {name: work, mountPath: /work}
      volumes:
        - name: work
          persistentVolumeClaim:
            claimName: interplay-work
