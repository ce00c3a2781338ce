# The precharge robustness study as a Kubernetes Indexed Job of four pods writing one dataset:
#   kubectl apply -f studies/kubernetes/precharge_robustness.yaml
# Each pod finds its shard from JOB_COMPLETION_INDEX (set by Kubernetes) and `--shards 4`, which
# must equal `completions`. A pod that is evicted or fails is restarted by the Job and, with
# `--resume`, keeps every finished part of its shard and redoes the rest. On deletion or
# preemption Kubernetes sends SIGTERM and waits terminationGracePeriodSeconds before SIGKILL:
# the run stops at the next batch, keeps its finished parts and exits 143.
# `image` is an image of yours holding the `hydrogas` binary and the studies/ directory;
# `results` is a ReadWriteMany volume that every pod mounts at /results.
apiVersion: batch/v1
kind: Job
metadata:
  name: hydrogas-precharge-robustness
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimit: 8
  template:
    spec:
      restartPolicy: OnFailure
      terminationGracePeriodSeconds: 120
      containers:
        - name: hydrogas
          image: hydrogas:0.1.0
          env:
            - name: HYDROGAS_STUDY
              value: studies/precharge_robustness.toml
            - name: HYDROGAS_OUT
              value: /results/precharge_robustness/
          command:
            - sh
            - -c
            - exec hydrogas run "$HYDROGAS_STUDY" -o "$HYDROGAS_OUT" --shards 4 --part-runs 256 --resume --progress-every 60
          resources:
            requests:
              cpu: "16"
              memory: 8Gi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: hydrogas-results
