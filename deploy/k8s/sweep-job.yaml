# An armsim sweep as a Kubernetes Indexed Job: one pod per shard, each reading its shard from
# JOB_COMPLETION_INDEX, all writing into one shared volume that holds the planned sweep folder.
#
#   armsim sweep plan SPEC --shards 8 --out /data/sweep     # into the volume, from any pod or machine
#   kubectl apply -f deploy/k8s/sweep-job.yaml               # completions = parallelism = shards
#   kubectl wait --for=condition=complete job/armsim-sweep --timeout=24h
#   kubectl run armsim-merge --rm -i --restart=Never --image=armsim:latest \
#     --overrides='...same volume...' -- armsim sweep merge /data/sweep
#
# Set `completions` to the plan's shard count (`armsim sweep status DIR --shards`). A pod that is
# retried skips the points its shard already wrote. The image is built from the repository's
# Dockerfile (`docker build -t armsim:latest .`).
apiVersion: batch/v1
kind: Job
metadata:
  name: armsim-sweep
  labels:
    app: armsim-sweep
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  maxFailedIndexes: 8
  template:
    metadata:
      labels:
        app: armsim-sweep
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: armsim:latest
          imagePullPolicy: IfNotPresent
          command: ["armsim", "sweep", "run", "/data/sweep", "--threads", "2"]
          env:
            - name: ARMSIM_CACHE
              value: /data/cache
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
            limits:
              memory: 4Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: armsim-sweep-data
